//! Monotone radix heap on `u64` keys, used by the Brandes fast path.
//!
//! Non-negative finite `f64` distances order exactly like their bit patterns,
//! so `dist.to_bits()` is a valid key. A radix heap requires that every pushed
//! key is `>=` the last popped key, which Dijkstra with non-negative weights
//! guarantees. All buckets keep their capacity between runs, so after warm-up
//! a search allocates nothing.

/// Bucket `0` holds keys equal to `last`; bucket `b >= 1` holds keys whose
/// highest bit differing from `last` is bit `b - 1`.
#[derive(Debug)]
pub(crate) struct RadixHeap {
    last: u64,
    len: usize,
    /// Bit `b - 1` set iff bucket `b` (1..=64) is non-empty.
    mask: u64,
    buckets: Vec<Vec<(u64, u32)>>,
}

impl RadixHeap {
    pub(crate) fn new() -> Self {
        Self {
            last: 0,
            len: 0,
            mask: 0,
            buckets: (0..65).map(|_| Vec::new()).collect(),
        }
    }

    #[inline]
    fn bucket_of(&self, key: u64) -> usize {
        64 - (key ^ self.last).leading_zeros() as usize
    }

    /// Empties the heap and resets the monotonicity bound to `0`.
    pub(crate) fn clear(&mut self) {
        if self.len != 0 {
            for b in &mut self.buckets {
                b.clear();
            }
        }
        self.last = 0;
        self.len = 0;
        self.mask = 0;
    }

    #[inline]
    pub(crate) fn push(&mut self, key: u64, item: u32) {
        debug_assert!(key >= self.last, "radix heap keys must be monotone");
        let b = self.bucket_of(key);
        self.buckets[b].push((key, item));
        if b != 0 {
            self.mask |= 1 << (b - 1);
        }
        self.len += 1;
    }

    /// Removes an entry with the smallest key (ties in unspecified order).
    #[inline]
    pub(crate) fn pop(&mut self) -> Option<(u64, u32)> {
        if self.buckets[0].is_empty() {
            if self.mask == 0 {
                return None;
            }
            let b = self.mask.trailing_zeros() as usize + 1;
            self.mask &= !(1 << (b - 1));
            let mut moving = std::mem::take(&mut self.buckets[b]);
            self.last = moving.iter().map(|&(k, _)| k).min().unwrap_or(self.last);
            for &(key, item) in &moving {
                let nb = self.bucket_of(key);
                // `nb < b` always: all keys in bucket `b` share bits above `b - 1` with
                // the new `last`, and bit `b - 1` too, since they all have it set.
                self.buckets[nb].push((key, item));
                if nb != 0 {
                    self.mask |= 1 << (nb - 1);
                }
            }
            moving.clear();
            self.buckets[b] = moving;
        }
        let top = self.buckets[0].pop();
        if top.is_some() {
            self.len -= 1;
        }
        top
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    #[test]
    fn pops_in_key_order_with_monotone_pushes() {
        let mut rng = SplitMix64::new(7);
        let mut h = RadixHeap::new();
        for round in 0..3 {
            h.clear();
            let mut reference = std::collections::BinaryHeap::new();
            let mut last = 0.0f64;
            h.push(0.0f64.to_bits(), 0);
            reference.push(std::cmp::Reverse((0u64, 0u32)));
            let mut count = 0u32;
            while let Some((k, _)) = h.pop() {
                let std::cmp::Reverse((rk, _)) = reference.pop().unwrap();
                assert_eq!(k, rk, "round {round}");
                let d = f64::from_bits(k);
                assert!(d >= last);
                last = d;
                if count < 2000 {
                    for _ in 0..rng.below(4) {
                        count += 1;
                        let nd = d + rng.range_f64(0.0, 300.0).floor();
                        h.push(nd.to_bits(), count);
                        reference.push(std::cmp::Reverse((nd.to_bits(), count)));
                    }
                }
            }
            assert!(reference.is_empty());
        }
    }
}
