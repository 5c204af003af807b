//! Work over a long sequence on several threads, its results kept in sequence order and
//! little held at once: what writing the result files of a full search needs (1.45 M rows
//! listed and formatted after the walk).

use rayon::prelude::*;

/// Maps `items` batch by batch (`batch` items each, the last one shorter) with `map`
/// (given the index of the batch's first item), on `threads` threads, and hands the
/// results to `sink` in the order of the batches. The items are taken a group of
/// 2·`threads` batches at a time, so that at most a group of items and of results is held.
/// The results are the same for any thread count; one thread (or a thread pool that cannot
/// be started) maps in this thread. Stops at `sink`'s first error.
pub(crate) fn map_in_order<T, R, E>(
    items: impl Iterator<Item = T>,
    threads: usize,
    batch: usize,
    map: impl Fn(usize, &[T]) -> R + Sync,
    mut sink: impl FnMut(R) -> Result<(), E>,
) -> Result<(), E>
where
    T: Send + Sync,
    R: Send,
{
    let (threads, batch) = (threads.max(1), batch.max(1));
    let group = batch * 2 * threads;
    let mut items = items;
    // Started at the first group of several batches: a short sequence spawns nothing.
    let mut pool: Option<Option<rayon::ThreadPool>> = None;
    let (mut buf, mut first) = (Vec::new(), 0);
    loop {
        buf.clear();
        buf.extend(items.by_ref().take(group));
        if buf.is_empty() {
            return Ok(());
        }
        if threads > 1 && buf.len() > batch && pool.is_none() {
            pool = Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .ok(),
            );
        }
        match pool.as_ref().and_then(Option::as_ref) {
            Some(pool) if buf.len() > batch => {
                let results: Vec<R> = pool.install(|| {
                    buf.par_chunks(batch)
                        .enumerate()
                        .map(|(b, items)| map(first + b * batch, items))
                        .collect()
                });
                for r in results {
                    sink(r)?;
                }
            }
            _ => {
                for (b, items) in buf.chunks(batch).enumerate() {
                    sink(map(first + b * batch, items))?;
                }
            }
        }
        first += buf.len();
    }
}

#[cfg(test)]
mod tests {
    use super::map_in_order;

    /// Every item once, in order, with its index, for any thread count and sequence length
    /// (empty, shorter than a batch, several groups); `sink`'s error stops the work.
    #[test]
    fn the_results_come_in_sequence_order() {
        for n in [0usize, 1, 6, 7, 50, 1000] {
            for threads in [1, 2, 3] {
                let mut seen = Vec::new();
                let r: Result<(), ()> = map_in_order(
                    0..n as u64,
                    threads,
                    7,
                    |first, items| (first, items.to_vec()),
                    |(first, items)| {
                        assert_eq!(first, seen.len(), "{n} items, {threads} threads");
                        seen.extend(items);
                        Ok(())
                    },
                );
                assert!(r.is_ok());
                assert_eq!(seen, (0..n as u64).collect::<Vec<_>>(), "{n}, {threads}");
            }
        }
        let mut calls = 0;
        let r = map_in_order(
            0..1000u64,
            2,
            7,
            |_, i| i.len(),
            |_| {
                calls += 1;
                if calls == 3 { Err("full") } else { Ok(()) }
            },
        );
        assert_eq!((r, calls), (Err("full"), 3));
    }
}
