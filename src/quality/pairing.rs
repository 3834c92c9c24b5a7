//! Pairing of equal keys through an open-addressing hash table.
//!
//! The Quickhull of [`super::hull`] and the EPA of [`super::fast`] glue the new facets of a step
//! to each other across their shared sub-ridges: each sub-ridge, keyed by its sorted vertex
//! indices, must occur exactly twice. A hash table pairs them in one pass, where sorting the keys
//! would cost O(k log k) moves of the entries.

/// An empty slot.
const EMPTY: u32 = u32::MAX;
/// Set in a slot whose entry has been paired (the rest of the slot is the entry's index): a key
/// that matches it is a third occurrence.
const PAIRED: u32 = 1 << 31;

/// Calls `link(i, j)` for each two entries `i < j` of `entries` whose keys are equal, and returns
/// whether every key occurs exactly twice. It stops with `false` at a key's third occurrence, and
/// returns `false` when a key occurs once; the pairs found before are linked all the same.
/// `table` is scratch space reused across calls.
pub(super) fn pair_equal<T, const K: usize>(
    entries: &[T],
    key: impl Fn(&T) -> &[u32; K],
    table: &mut Vec<u32>,
    mut link: impl FnMut(usize, usize),
) -> bool {
    if entries.len() % 2 != 0 || entries.len() >= PAIRED as usize {
        return false;
    }
    // At most half full, so probe chains stay short.
    let bits = (2 * entries.len()).next_power_of_two().trailing_zeros().max(1);
    let mask = (1usize << bits) - 1;
    table.clear();
    table.resize(mask + 1, EMPTY);
    let mut pairs = 0;
    for (i, entry) in entries.iter().enumerate() {
        let k = key(entry);
        let mut pos = (hash(k) >> (64 - bits)) as usize;
        loop {
            let slot = table[pos];
            if slot == EMPTY {
                table[pos] = i as u32;
                break;
            }
            let j = (slot & !PAIRED) as usize;
            if key(&entries[j]) == k {
                if slot & PAIRED != 0 {
                    return false;
                }
                table[pos] = slot | PAIRED;
                link(j, i);
                pairs += 1;
                break;
            }
            pos = (pos + 1) & mask;
        }
    }
    2 * pairs == entries.len()
}

/// A hash of a key: its entries packed two to a 64-bit word, each word times its own odd
/// constant (the products do not wait on each other), summed and mixed by one multiplication;
/// the slot is taken from the top bits.
fn hash<const K: usize>(key: &[u32; K]) -> u64 {
    const ODD: [u64; 4] = [
        0x9e37_79b9_7f4a_7c15,
        0xc2b2_ae3d_27d4_eb4f,
        0x1656_67b1_9e37_79f9,
        0xff51_afd7_ed55_8ccd,
    ];
    let mut sum = 0u64;
    for (j, pair) in key.chunks(2).enumerate() {
        let word = pair.iter().rev().fold(0u64, |w, &x| (w << 32) | u64::from(x));
        sum = sum.wrapping_add(word.wrapping_mul(ODD[j % 4]));
    }
    (sum ^ (sum >> 29)).wrapping_mul(ODD[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pairs of `keys` that [`pair_equal`] links, and what it returns.
    fn paired(keys: &[[u32; 2]]) -> (Vec<(usize, usize)>, bool) {
        let mut links = Vec::new();
        let closed = pair_equal(keys, |k| k, &mut Vec::new(), |a, b| links.push((a, b)));
        (links, closed)
    }

    #[test]
    fn pairs_keys_that_occur_twice_and_refuses_any_other_count() {
        let (links, closed) = paired(&[[1, 2], [3, 4], [1, 2], [3, 4]]);
        assert!(closed);
        assert_eq!(links, vec![(0, 2), (1, 3)]);
        // Once, three times, four times: not a closed horizon.
        assert!(!paired(&[[1, 2], [1, 2], [5, 6], [7, 8]]).1);
        assert!(!paired(&[[1, 2], [1, 2], [1, 2], [7, 8]]).1);
        assert!(!paired(&[[1, 2], [1, 2], [1, 2], [1, 2]]).1);
        assert!(paired(&[]).1);
    }
}
