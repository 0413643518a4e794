//! The iteration order of a `std::unordered_map<std::string, T>` of GCC's libstdc++, which
//! OpenSCAD 2021.01 evaluates a call's arguments in (`EvalContext::resolveArguments` returns one,
//! `Context::setVariables` walks it).
//!
//! Keys are hashed with libstdc++'s `std::hash<std::string>` (`_Hash_bytes`, a 64-bit Murmur
//! hash with seed `0xc70f6907`) into buckets; the table starts with 13 buckets and grows by
//! its prime rehash policy. A key inserted into an empty bucket goes to the front of the
//! table's list, one inserted into a non-empty bucket goes before that bucket's first key;
//! iteration follows the list. Only the order of first insertion matters (a key given again
//! keeps its place).

use smallvec::SmallVec;

/// libstdc++'s `_Hash_bytes(data, len, 0xc70f6907)` for a 64-bit `size_t`.
fn hash_bytes(data: &[u8]) -> u64 {
    const MUL: u64 = (0xc6a4_a793u64 << 32) + 0x5bd1_e995;
    const SEED: u64 = 0xc70f_6907;
    let shift_mix = |v: u64| v ^ (v >> 47);
    let len = data.len();
    let aligned = len & !7;
    let mut hash = SEED ^ (len as u64).wrapping_mul(MUL);
    for chunk in data[..aligned].chunks_exact(8) {
        let word = u64::from_le_bytes(chunk.try_into().expect("8 bytes"));
        let d = shift_mix(word.wrapping_mul(MUL)).wrapping_mul(MUL);
        hash ^= d;
        hash = hash.wrapping_mul(MUL);
    }
    let rest = &data[aligned..];
    if !rest.is_empty() {
        // The remaining bytes, little-endian.
        let mut d = 0u64;
        for &b in rest.iter().rev() {
            d = (d << 8) + u64::from(b);
        }
        hash ^= d;
        hash = hash.wrapping_mul(MUL);
    }
    hash = shift_mix(hash).wrapping_mul(MUL);
    shift_mix(hash)
}

/// The smallest prime of libstdc++'s bucket sizes at least `n` (its table holds every prime up
/// to a few hundred, which is as far as calls go).
fn next_bucket_count(n: u64) -> u64 {
    const FAST: [u64; 14] = [2, 2, 2, 3, 5, 5, 7, 7, 11, 11, 11, 11, 13, 13];
    if (n as usize) < FAST.len() {
        return FAST[n as usize];
    }
    let is_prime = |p: u64| {
        p >= 2
            && (2..)
                .take_while(|d| d * d <= p)
                .all(|d| !p.is_multiple_of(d))
    };
    (n..).find(|&p| is_prime(p)).unwrap_or(n)
}

/// The order in which an unordered map iterates `keys` inserted in this order (distinct keys).
/// Calls have few arguments: up to eight keys need no allocation, and one key none at all.
pub(crate) fn iteration_order(keys: &[&str]) -> SmallVec<[usize; 8]> {
    if keys.len() <= 1 {
        return (0..keys.len()).collect();
    }
    let hashes: SmallVec<[u64; 8]> = keys.iter().map(|k| hash_bytes(k.as_bytes())).collect();
    let mut buckets: u64 = 1;
    let mut next_resize: u64 = 0;
    // The table's list of keys (indices into `keys`).
    let mut list: SmallVec<[usize; 8]> = SmallVec::with_capacity(keys.len());
    let place = |list: &mut SmallVec<[usize; 8]>, i: usize, buckets: u64| {
        let b = hashes[i] % buckets;
        match list.iter().position(|&j| hashes[j] % buckets == b) {
            Some(first) => list.insert(first, i),
            None => list.insert(0, i),
        }
    };
    for i in 0..keys.len() {
        let elements = i as u64;
        // _Prime_rehash_policy::_M_need_rehash(buckets, elements, 1) with max load factor 1.
        if elements + 1 > next_resize {
            let min = (elements + 1).max(if next_resize == 0 { 11 } else { 0 });
            if min >= buckets {
                let n = next_bucket_count((min + 1).max(buckets * 2));
                next_resize = n;
                buckets = n;
                let old = std::mem::take(&mut list);
                for j in old {
                    place(&mut list, j, buckets);
                }
            } else {
                next_resize = buckets;
            }
        }
        place(&mut list, i, buckets);
    }
    list
}

#[cfg(test)]
mod tests {
    use super::*;

    // Expected values printed by a C++ program built with g++ 12.2 (Debian), the compiler of
    // Debian's OpenSCAD 2021.01: `std::hash<std::string>{}(s)`, and the values (insertion
    // indices) of an `unordered_map` filled in order, as iteration visits them.

    #[test]
    fn hashes_are_libstdcxx() {
        assert_eq!(hash_bytes(b""), 6_142_509_188_972_423_790);
        assert_eq!(hash_bytes(b"a"), 4_993_892_634_952_068_459);
        assert_eq!(hash_bytes(b"hello world, long"), 15_988_289_443_725_465_767);
    }

    #[test]
    fn iteration_is_libstdcxx() {
        assert_eq!(iteration_order(&["x", "y"]).as_slice(), [1, 0]);
        assert_eq!(iteration_order(&["y", "q"]).as_slice(), [1, 0]);
        assert_eq!(iteration_order(&["n", "$fn"]).as_slice(), [1, 0]);
        assert_eq!(
            iteration_order(&["a", "b", "c", "d", "e"]).as_slice(),
            [4, 2, 1, 3, 0]
        );
        let many = [
            "r", "d", "$fn", "$fa", "$fs", "h", "r1", "r2", "center", "d1", "d2", "x", "y", "z",
            "w",
        ];
        // Fifteen keys: the table has grown from 13 to 29 buckets.
        assert_eq!(
            iteration_order(&many).as_slice(),
            [14, 13, 0, 12, 1, 2, 3, 4, 11, 9, 5, 6, 7, 8, 10]
        );
        assert!(iteration_order(&[]).is_empty());
        assert_eq!(iteration_order(&["only"]).as_slice(), [0]);
    }
}
