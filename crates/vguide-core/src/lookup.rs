//! Lookups in sorted tables that start from a guess: a servo-rate query lands near the last
//! one (or, in an evenly sampled table, near where its value says), so galloping out from
//! the guess brackets the answer in a few steps instead of a search of the whole table.

/// `table.partition_point(|&c| c <= x)` for an ascending `table`, found by doubling steps
/// from `guess` to a bracket that holds the answer and a binary search of only that
/// bracket. The result is the same whatever the guess (any `guess` is clamped into range).
/// Inlined where it is called for the usual servo-rate case, `x` still in the guess's
/// interval; the search itself stays out of line.
#[inline]
pub(crate) fn partition_from(table: &[f64], guess: usize, x: f64) -> usize {
    if holds(table, guess, x) {
        return guess + 1;
    }
    partition_searched(table, guess, x)
}

/// True when `x` lies in the interval from entry `guess` (the last's running on past the
/// end): where [`partition_from`] answers `guess + 1`.
#[inline(always)]
fn holds(table: &[f64], guess: usize, x: f64) -> bool {
    match table.get(guess) {
        Some(&start) => start <= x && table.get(guess + 1).is_none_or(|&end| x < end),
        None => false,
    }
}

/// [`partition_from`] searched by doubling steps from `guess` (clamped into range; the
/// bracket holds the answer whether or not `x` is in the guess's interval).
#[inline(never)]
fn partition_searched(table: &[f64], guess: usize, x: f64) -> usize {
    let n = table.len();
    if n == 0 {
        return 0;
    }
    let (lo, hi) = bracket(table, guess.min(n - 1), x);
    lo + table[lo..hi].partition_point(|&c| c <= x)
}

/// Indices `lo..hi` such that every entry before `lo` is `<= x` and every entry from `hi`
/// on is `> x`, found by steps from `guess` that double, so a bracket `d` entries away
/// takes about `log2(d)` of them. Entry `hi` itself is one found `> x` (or `hi` is the
/// table's length), so the bracket holds no entry known to be past the answer.
fn bracket(table: &[f64], guess: usize, x: f64) -> (usize, usize) {
    let n = table.len();
    let mut step = 1;
    if table[guess] <= x {
        let mut lo = guess;
        loop {
            let next = lo + step;
            if next >= n {
                return (lo, n);
            }
            if table[next] > x {
                return (lo, next);
            }
            lo = next;
            step *= 2;
        }
    } else {
        let mut hi = guess;
        loop {
            if hi < step {
                return (0, hi);
            }
            let next = hi - step;
            if table[next] <= x {
                return (next, hi);
            }
            hi = next;
            step *= 2;
        }
    }
}

/// Where `x` would sit in an ascending `table` if its entries were evenly spaced: a
/// guess for [`partition_from`].
pub(crate) fn even_guess(table: &[f64], x: f64) -> usize {
    let (Some(&first), Some(&last)) = (table.first(), table.last()) else {
        return 0;
    };
    let span = last - first;
    if span > 0.0 {
        // A NaN or out-of-range fraction saturates into range in the cast.
        ((x - first) / span * (table.len() - 1) as f64) as usize
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn galloping_from_any_guess_finds_the_partition_point(
            steps in prop::collection::vec(1e-6f64..1.0, 1..200),
            guess in 0usize..400,
            x in -1.0f64..120.0,
        ) {
            let table: Vec<f64> = steps.iter().scan(0.0, |acc, d| { *acc += d; Some(*acc) }).collect();
            let expected = table.partition_point(|&c| c <= x);
            prop_assert_eq!(partition_from(&table, guess, x), expected);
            prop_assert_eq!(partition_from(&table, even_guess(&table, x), x), expected);
            // Exactly on an entry, too.
            let on = table[guess % table.len()];
            prop_assert_eq!(partition_from(&table, guess / 2, on), table.partition_point(|&c| c <= on));
            // Inside the guess's own interval, on its first entry, and past the last
            // entry from the last guess (where the search can stop at once).
            let g = guess % table.len();
            let next = table.get(g + 1).copied().unwrap_or(table[g] + 1.0);
            for inside in [table[g], table[g] + (next - table[g]) * 0.5, next] {
                prop_assert_eq!(
                    partition_from(&table, g, inside),
                    table.partition_point(|&c| c <= inside)
                );
            }
        }
    }

    proptest! {
        /// Ascending need not be strictly ascending: with repeated entries the answer is
        /// past the last of a run equal to `x`, whichever end of the run the guess is at.
        #[test]
        fn galloping_over_repeated_entries_finds_the_partition_point(
            steps in prop::collection::vec(prop_oneof![Just(0.0), Just(1.0)], 1..64),
            guess in 0usize..128,
        ) {
            let table: Vec<f64> = steps.iter().scan(0.0, |acc, d| { *acc += d; Some(*acc) }).collect();
            for x in table.iter().copied().chain([-0.5, 0.5, table[table.len() - 1] + 0.5]) {
                prop_assert_eq!(partition_from(&table, guess, x), table.partition_point(|&c| c <= x));
            }
        }
    }

    #[test]
    fn a_run_of_equal_entries_is_passed_whole_from_either_side() {
        // partition_point(c <= 1) on [0, 1, 1, 2] is 3: past both 1s.
        let table = [0.0, 1.0, 1.0, 2.0];
        for guess in 0..table.len() {
            assert_eq!(partition_from(&table, guess, 1.0), 3, "from guess {guess}");
        }
        // Upward from 0 the bracket must not stop at the first 1 (which is not > 1): its
        // end is entry 3, the first > 1.
        assert_eq!(bracket(&table, 0, 1.0), (1, 3));
    }

    /// The brackets worked by hand on the table `0, 1, …, 999` (entry `i` is `i`): the steps
    /// double, 1, 2, 4, …, from the guess.
    #[test]
    fn the_bracket_gallops_out_by_doubling_steps() {
        let table: Vec<f64> = (0..1000).map(f64::from).collect();
        // Upward from 0: entries 1, 3, 7, …, 63 are <= 100.5, and 63 + 64 = 127 is not.
        assert_eq!(bracket(&table, 0, 100.5), (63, 127));
        // Upward to the end: 511 + 512 = 1023 is past the last entry.
        assert_eq!(bracket(&table, 0, 999.5), (511, 1000));
        // Downward from 999: 998, 996, 992, 984, 968, 936 are > 900.5, and 936 - 64 = 872
        // is not.
        assert_eq!(bracket(&table, 999, 900.5), (872, 936));
        // Downward to the start: from 488 the next step, 512, would pass entry 0.
        assert_eq!(bracket(&table, 999, 0.5), (0, 488));
        // From entry 1 for an x below the whole table: entry 0 is > x too, so the bracket
        // is empty, (0, 0).
        assert_eq!(bracket(&[0.0, 1.0, 2.0, 3.0], 1, -1.0), (0, 0));
    }

    #[test]
    fn the_guess_holds_only_inside_its_own_interval() {
        let table = [0.0, 1.0, 2.0];
        assert!(holds(&table, 1, 1.0) && holds(&table, 1, 1.5));
        assert!(!holds(&table, 1, 2.0) && !holds(&table, 1, 0.5));
        // The last entry's interval runs on past the end; no entry is past the last.
        assert!(holds(&table, 2, 5.0) && !holds(&table, 3, 5.0));
        assert_eq!(partition_from(&table, 1, 1.5), 2);
    }

    #[test]
    fn the_even_guess_is_where_an_evenly_spaced_table_holds_x() {
        // Entries 1, 3, 5, 7, 9: x sits (x - 1) / 2 entries in.
        let table = [1.0, 3.0, 5.0, 7.0, 9.0];
        for (x, entry) in [(1.0, 0), (2.9, 0), (3.0, 1), (7.0, 3), (8.9, 3), (9.0, 4)] {
            assert_eq!(even_guess(&table, x), entry, "x = {x}");
        }
        // Below the table the cast saturates to 0; past it the guess is past the last
        // entry, which the lookup clamps.
        assert_eq!(even_guess(&table, -5.0), 0);
        assert_eq!(even_guess(&table, 1e9), 499_999_999);
        assert_eq!(even_guess(&table, f64::INFINITY), usize::MAX);
        // A table of one value has no spacing: entry 0, not a division by zero.
        assert_eq!(even_guess(&[2.0, 2.0], 3.0), 0);
    }

    #[test]
    fn nan_and_empty_tables_behave_as_partition_point() {
        let table = [0.0, 1.0, 2.0];
        assert_eq!(partition_from(&table, 1, f64::NAN), 0);
        assert_eq!(
            partition_from(&table, even_guess(&table, f64::NAN), f64::NAN),
            0
        );
        assert_eq!(partition_from(&[], 3, 1.0), 0);
        assert_eq!(even_guess(&[], 1.0), 0);
    }
}
