//! Small 2-D vector helpers.

/// A 2-D vector / point in local metres.
pub type V2 = [f64; 2];

#[inline]
pub(crate) fn sub(a: V2, b: V2) -> V2 {
    [a[0] - b[0], a[1] - b[1]]
}
#[inline]
pub(crate) fn add(a: V2, b: V2) -> V2 {
    [a[0] + b[0], a[1] + b[1]]
}
#[inline]
pub(crate) fn scale(a: V2, s: f64) -> V2 {
    [a[0] * s, a[1] * s]
}
#[inline]
pub(crate) fn dot(a: V2, b: V2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
#[inline]
pub(crate) fn cross(a: V2, b: V2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
/// Euclidean norm computed as `sqrt(x*x + y*y)` (like numpy, not `hypot`).
#[inline]
pub(crate) fn norm(a: V2) -> f64 {
    (a[0] * a[0] + a[1] * a[1]).sqrt()
}
/// `(a / |a|, |a|)`, with the zero vector for `|a| == 0` (pysocialforce's `normalize`).
#[inline]
pub(crate) fn normalize(a: V2) -> (V2, f64) {
    let n = norm(a);
    if n == 0.0 {
        ([0.0, 0.0], 0.0)
    } else {
        ([a[0] / n, a[1] / n], n)
    }
}

/// Nearest point of segment `[a, b]` to `p`.
#[inline]
pub(crate) fn nearest_on_segment(p: V2, a: V2, b: V2) -> V2 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    if l2 == 0.0 {
        return a;
    }
    let t = (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0);
    [a[0] + t * ab[0], a[1] + t * ab[1]]
}

/// numpy's `linspace(start, stop, num)` with the same arithmetic (endpoint included).
pub(crate) fn linspace(start: f64, stop: f64, num: usize) -> Vec<f64> {
    match num {
        0 => Vec::new(),
        1 => vec![start],
        _ => {
            let div = (num - 1) as f64;
            let delta = stop - start;
            let step = delta / div;
            let mut v: Vec<f64> = (0..num)
                .map(|i| {
                    let y = i as f64;
                    if step == 0.0 {
                        (y / div) * delta + start
                    } else {
                        y * step + start
                    }
                })
                .collect();
            v[num - 1] = stop;
            v
        }
    }
}

/// Parameter `s` in [0, 1] at which the step `p0 -> p1` crosses segment `[a, b]`, if it does.
pub(crate) fn crossing(p0: V2, p1: V2, a: V2, b: V2) -> Option<f64> {
    let r = sub(p1, p0);
    let s = sub(b, a);
    let den = cross(r, s);
    if den == 0.0 {
        return None;
    }
    let qp = sub(a, p0);
    let t = cross(qp, s) / den;
    let u = cross(qp, r) / den;
    if (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u) && !(t == 0.0 && u == 0.0) {
        Some(t)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_matches_numpy() {
        // numpy.linspace(0, 1, 5) -> [0, .25, .5, .75, 1]
        assert_eq!(linspace(0.0, 1.0, 5), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(linspace(2.0, 2.0, 3), vec![2.0, 2.0, 2.0]);
        assert_eq!(linspace(3.0, 4.0, 1), vec![3.0]);
        assert!(linspace(3.0, 4.0, 0).is_empty());
    }

    #[test]
    fn nearest_point() {
        assert_eq!(
            nearest_on_segment([1.0, 1.0], [0.0, 0.0], [2.0, 0.0]),
            [1.0, 0.0]
        );
        assert_eq!(
            nearest_on_segment([-1.0, 1.0], [0.0, 0.0], [2.0, 0.0]),
            [0.0, 0.0]
        );
        assert_eq!(
            nearest_on_segment([5.0, 1.0], [0.0, 0.0], [2.0, 0.0]),
            [2.0, 0.0]
        );
    }

    #[test]
    fn crossing_works() {
        let t = crossing([-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]).unwrap();
        assert!((t - 0.5).abs() < 1e-12);
        assert!(crossing([-1.0, 2.0], [1.0, 2.0], [0.0, -1.0], [0.0, 1.0]).is_none());
    }
}
