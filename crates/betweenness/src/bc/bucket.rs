//! The cyclic bucket queue of the fast searches (Dial's algorithm).
//!
//! Kept apart from the searches because its layout is what makes them fast:
//! a fixed number of buckets (so indices are masked by a constant), an
//! occupancy bitmap to skip empty buckets 64 at a time, and one flat pool
//! with a fixed room per bucket, so a push is a store and a length update
//! with no capacity check. The relaxation itself (`relax!` in `search.rs`)
//! and the search loops live with the other searches.

/// Buckets of the cyclic bucket queue. A fixed number, so that bucket
/// indices are masked by a constant and every queue array has a length the
/// compiler knows: the relaxation has no bounds check on them and keeps no
/// lengths or masks in its scarce registers.
pub(super) const BUCKETS: usize = 1 << 13;
/// Words of the bucket occupancy bitmap.
pub(super) const WORDS: usize = BUCKETS / 64;

/// First non-empty bucket at or after `idx`, cyclically, by the occupancy
/// bitmap (one bit per bucket); `None` if all are empty.
#[inline]
pub(super) fn next_bucket(occupied: &[u64; WORDS], mut idx: usize) -> Option<usize> {
    // One more word than there are, for the low bits of the first one.
    for _ in 0..=WORDS {
        let word = occupied[(idx >> 6) & (WORDS - 1)] & (u64::MAX << (idx & 63));
        if word != 0 {
            return Some((idx & !63 & (BUCKETS - 1)) | word.trailing_zeros() as usize);
        }
        idx = ((idx | 63) + 1) & (BUCKETS - 1);
    }
    None
}

/// Storage of the bucket queue: every bucket has room for `cap` node ids in
/// one flat array, so a push is a store and a length update, with no
/// capacity check and no call (a possible reallocation in the relaxation
/// loop made the compiler keep its values on the stack). Entries hold no
/// distance: a node's first entry reached is taken with the node's
/// distance at that time, which is final (no arc is shorter than a bucket,
/// or the light-arc heap orders the bucket), and its later entries are
/// skipped as [`NodeState::settled`](super::search::NodeState::settled). A
/// full bucket takes further entries over its own (never another bucket's);
/// the search checks each bucket's length when it reaches it, and one that
/// overflowed is undone and redone with four times the room, up to
/// [`MAX_CAP`]; beyond that the radix heap takes over. The searches take
/// `cap` as a constant (one copy of the loop per room size), so the pool is
/// an array of arrays to them.
#[derive(Debug)]
pub(super) struct BucketPool {
    /// Entries of bucket `b`: `entries[b * cap..][..lens[b]]`.
    pub(super) entries: Vec<u32>,
    pub(super) lens: Box<[u32; BUCKETS]>,
    /// One bit per bucket: set iff the bucket is non-empty.
    pub(super) occupied: Box<[u64; WORDS]>,
    /// Room per bucket: 8, 32, 128 or [`MAX_CAP`].
    pub(super) cap: usize,
    /// The room needed exceeded [`MAX_CAP`]: use the radix heap.
    pub(super) exhausted: bool,
}

/// The bucket queue as one search sees it: the pool's arrays, with their
/// sizes in their types, and the inverse bucket width.
pub(super) struct Queue<'a, const CAP: usize> {
    pub(super) entries: &'a mut [[u32; CAP]; BUCKETS],
    pub(super) lens: &'a mut [u32; BUCKETS],
    pub(super) occupied: &'a mut [u64; WORDS],
    pub(super) inv: f64,
}

impl<'a, const CAP: usize> Queue<'a, CAP> {
    pub(super) fn new(pool: &'a mut BucketPool, inv: f64) -> Self {
        debug_assert_eq!(pool.cap, CAP);
        let (buckets, _) = pool.entries.as_chunks_mut::<CAP>();
        Self {
            entries: buckets.try_into().expect("BUCKETS buckets of CAP entries"),
            lens: &mut pool.lens,
            occupied: &mut pool.occupied,
            inv,
        }
    }
}

/// Largest room per bucket (node ids, 4 bytes each): 16 MiB per thread.
pub(super) const MAX_CAP: usize = 512;

impl BucketPool {
    /// A pool with room for 8 entries per bucket, or an empty one that is
    /// never used (`buckets == false`: a search without bucket queue).
    pub(super) fn new(buckets: bool) -> Self {
        let cap = 8;
        Self {
            entries: vec![0; if buckets { BUCKETS * cap } else { 0 }],
            lens: Box::new([0; BUCKETS]),
            occupied: Box::new([0; WORDS]),
            cap,
            exhausted: !buckets,
        }
    }

    /// Empties every bucket and gives each four times the room; marks the
    /// pool exhausted instead if that would exceed [`MAX_CAP`].
    pub(super) fn grow(&mut self) {
        self.lens.fill(0);
        self.occupied.fill(0);
        let cap = self.cap * 4;
        if cap > MAX_CAP {
            self.exhausted = true;
            return;
        }
        self.cap = cap;
        self.entries.resize(BUCKETS * cap, 0);
    }
}

/// `round(x)` for `0 <= x < 2^51`, branch-free (no saturating cast).
#[inline]
pub(super) fn round_small(x: f64) -> usize {
    const MAGIC: f64 = 4_503_599_627_370_496.0; // 2^52
    ((x + MAGIC).to_bits() - MAGIC.to_bits()) as usize
}
