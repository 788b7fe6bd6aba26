//! A bounded, thread-safe least-recently-used cache for rendered tiles, and ETags.

use std::hash::Hash;
use std::num::NonZeroUsize;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// A bounded LRU map shared between threads: at most so many entries and, with a weight
/// function, so many bytes.
#[derive(Debug)]
pub struct TileCache<K: Hash + Eq, V: Clone> {
    inner: Mutex<Held<K, V>>,
    max_bytes: usize,
    weigh: fn(&V) -> usize,
    hits: AtomicU64,
    misses: AtomicU64,
}

#[derive(Debug)]
struct Held<K: Hash + Eq, V> {
    lru: lru::LruCache<K, V>,
    bytes: usize,
}

impl<K: Hash + Eq, V: Clone> TileCache<K, V> {
    /// A cache holding at most `capacity` entries (at least one).
    pub fn new(capacity: usize) -> Self {
        Self::with_budget(capacity, usize::MAX, |_| 0)
    }

    /// A cache of at most `capacity` entries whose `weigh`ts add up to at most `max_bytes`.
    pub fn with_budget(capacity: usize, max_bytes: usize, weigh: fn(&V) -> usize) -> Self {
        TileCache {
            inner: Mutex::new(Held {
                lru: lru::LruCache::new(NonZeroUsize::new(capacity.max(1)).expect("at least one")),
                bytes: 0,
            }),
            max_bytes,
            weigh,
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
        }
    }

    /// Bytes held now (by the weight function; 0 without one).
    pub fn bytes(&self) -> usize {
        self.inner.lock().unwrap_or_else(|e| e.into_inner()).bytes
    }

    /// The value for `key`, marking it recently used.
    pub fn get(&self, key: &K) -> Option<V> {
        let v = self
            .inner
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .lru
            .get(key)
            .cloned();
        let counter = if v.is_some() {
            &self.hits
        } else {
            &self.misses
        };
        counter.fetch_add(1, Ordering::Relaxed);
        v
    }

    /// Stores a value, evicting least recently used entries while over either bound.
    pub fn put(&self, key: K, value: V) {
        let w = (self.weigh)(&value);
        let mut h = self.inner.lock().unwrap_or_else(|e| e.into_inner());
        h.bytes += w;
        if let Some((_, old)) = h.lru.push(key, value) {
            // The replaced value, or the entry evicted for room.
            h.bytes -= (self.weigh)(&old);
        }
        while h.bytes > self.max_bytes {
            match h.lru.pop_lru() {
                Some((_, old)) => h.bytes -= (self.weigh)(&old),
                None => break,
            }
        }
    }

    /// Entries held now.
    pub fn len(&self) -> usize {
        self.inner
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .lru
            .len()
    }

    /// True when nothing is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(hits, misses)` so far.
    pub fn stats(&self) -> (u64, u64) {
        (
            self.hits.load(Ordering::Relaxed),
            self.misses.load(Ordering::Relaxed),
        )
    }
}

/// A strong ETag (quoted) for a body: 64-bit FNV-1a of the bytes and their length.
pub fn etag(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("\"{h:016x}-{:x}\"", bytes.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evicts_least_recently_used() {
        let c = TileCache::new(2);
        c.put(1, "a");
        c.put(2, "b");
        assert_eq!(c.get(&1), Some("a"));
        c.put(3, "c");
        assert_eq!(c.get(&2), None);
        assert_eq!(c.get(&1), Some("a"));
        assert_eq!(c.len(), 2);
        assert_eq!(c.stats(), (2, 1));
    }

    #[test]
    fn bounded_in_bytes() {
        let c: TileCache<u32, Vec<u8>> = TileCache::with_budget(100, 250, |v| v.len());
        for k in 0..3 {
            c.put(k, vec![0; 100]);
        }
        assert_eq!((c.len(), c.bytes()), (2, 200));
        assert_eq!(c.get(&0), None);
        // Replacing a value re-weighs it.
        c.put(2, vec![0; 10]);
        assert_eq!(c.bytes(), 110);
        // A value over the whole budget is not kept.
        c.put(9, vec![0; 1000]);
        assert_eq!(c.get(&9), None);
        assert!(c.bytes() <= 250);
    }

    #[test]
    fn etags_differ_by_content() {
        assert_eq!(etag(b"abc"), etag(b"abc"));
        assert_ne!(etag(b"abc"), etag(b"abd"));
        assert!(etag(b"").starts_with('"'));
    }
}
