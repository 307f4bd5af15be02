//! Ordered parallel execution with a reorder buffer.
//!
//! The jobs of a run are a list of job-id ranges; their *positions* `0, 1, …, n − 1` number
//! them in that order. Worker threads take positions from one shared counter, a chunk at a
//! time, so a slow job (a stiff simulation, a long transient) never leaves the other cores
//! idle. Outputs arrive in any order; the consumer — the dataset writer, on the calling thread —
//! receives them strictly in position order, so the rows on disk do not depend on the number of
//! threads. A worker never takes a position more than `lookahead` ahead of the next one the
//! consumer waits for, which bounds the outputs held in memory by `lookahead + threads · chunk`
//! whatever the number of jobs. A worker sends the outputs of a chunk in one message, so the
//! consumer wakes once per chunk, not once per job (with ~20 µs jobs the per-message wake-ups
//! cost the consumer thread as much as the Parquet encoding).
//!
//! With [`Options::consumer_computes`] (for kinds whose jobs take micro- to milliseconds) the
//! consumer is one of the `threads`: whenever no output is ready to write it has a chunk run,
//! beside `threads − 1` workers, and waits for it. A run then keeps exactly `threads` cores
//! busy — the writer does not take a core's share from the workers — and one thread is a
//! sequential run. The consumer's chunks run on a thread of their own (the consumer is idle
//! meanwhile), so that a stop is answered within the grace period even when one of those jobs
//! turns out to be long.
//!
//! A stop request (a signal) ends the hand-out of new positions. The consumer then keeps
//! receiving the outputs of the jobs already started, for at most `grace`, and returns how far
//! it got: every output it was given is a contiguous prefix of the positions.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How the workers are run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    /// Worker threads (at least 1).
    pub threads: usize,
    /// Positions a worker takes at a time (at least 1; larger for cheap jobs).
    pub chunk: usize,
    /// How far (in positions) workers may run ahead of the consumer (at least `chunk`).
    pub lookahead: usize,
    /// After a stop request, how long the consumer waits for jobs already started.
    pub grace: Duration,
    /// The consumer runs chunks too when it has nothing to write (`threads − 1` workers
    /// beside it). For cheap jobs only: the consumer writes nothing while it runs a chunk.
    pub consumer_computes: bool,
}

/// How an ordered run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Every position was delivered.
    Complete,
    /// A stop was requested; the first `delivered` positions were delivered, the rest not.
    Stopped {
        /// Positions delivered (a prefix).
        delivered: u64,
        /// Positions handed out but not delivered when the grace period ended: jobs still
        /// running, and jobs finished behind one of them (their outputs are dropped).
        abandoned: u64,
    },
}

/// Why an ordered run failed.
#[derive(Debug, thiserror::Error)]
pub enum OrderedError<E> {
    /// The consumer returned an error; the workers were told to stop.
    #[error(transparent)]
    Sink(E),
    /// A worker thread could not be started.
    #[error("cannot start worker thread {index}: {source}")]
    Spawn {
        /// Which worker.
        index: usize,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A job panicked outside the job's own panic guard.
    #[error("job {job_id} panicked in a worker thread")]
    WorkerPanic {
        /// The job.
        job_id: u64,
    },
}

/// The job ids of a run, in order, as ranges `[start, end)`; position `k` is the `k`-th id.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Positions {
    ranges: Vec<(u64, u64)>,
    /// `offsets[i]` = positions before range `i`.
    offsets: Vec<u64>,
    total: u64,
}

impl Positions {
    /// The ids of `ranges` (empty ranges are skipped), in the given order.
    pub fn new(ranges: &[(u64, u64)]) -> Self {
        let ranges: Vec<_> = ranges.iter().copied().filter(|(a, b)| b > a).collect();
        let mut offsets = Vec::with_capacity(ranges.len());
        let mut total = 0;
        for &(a, b) in &ranges {
            offsets.push(total);
            total += b - a;
        }
        Self {
            ranges,
            offsets,
            total,
        }
    }

    /// Number of positions.
    pub fn len(&self) -> u64 {
        self.total
    }

    /// True when there is nothing to run.
    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// The job id at position `pos < len()`.
    pub fn id(&self, pos: u64) -> u64 {
        let i = self.offsets.partition_point(|&o| o <= pos) - 1;
        self.ranges[i].0 + (pos - self.offsets[i])
    }
}

struct Shared<T> {
    /// (next position to hand out, positions delivered to the consumer).
    state: Mutex<(u64, u64)>,
    /// Chunks the consumer is done with, per worker: each worker drops its own, so that every
    /// output is freed on the thread that allocated it (a free into another thread's malloc
    /// arena contends for that arena's lock: with ~10 µs jobs that cost a quarter of the CPU
    /// time of a two-thread run).
    delivered_chunks: Vec<Mutex<Vec<Vec<T>>>>,
    moved: Condvar,
    /// Set when the consumer gives up (error, stop, or done): workers take nothing more.
    quit: AtomicBool,
}

enum Message<T> {
    /// The outputs of the chunk starting at this position, in position order, and the worker
    /// that computed them (`None`: the consumer).
    Done(u64, Vec<T>, Option<usize>),
    Panicked(u64),
}

/// Run `compute(id)` for every position of `jobs` on `opts.threads` workers and hand the
/// outputs to `sink(id, &output)` in position order (the workers drop them afterwards).
///
/// Workers check `stop` before taking a chunk. `sink` runs on the calling thread. On
/// [`Outcome::Complete`] every worker has been joined; after a stop or an error, workers still
/// inside a job are left to finish it on their own (their outputs are dropped), so the caller
/// is never held longer than `grace` by a slow job.
pub fn run_ordered<T, E>(
    jobs: &Positions,
    opts: &Options,
    stop: &Arc<AtomicBool>,
    compute: Arc<dyn Fn(u64) -> T + Send + Sync>,
    sink: &mut dyn FnMut(u64, &T) -> Result<(), E>,
) -> Result<Outcome, OrderedError<E>>
where
    T: Send + 'static,
{
    let total = jobs.len();
    if total == 0 {
        return Ok(Outcome::Complete);
    }
    let threads = opts.threads.max(1);
    let chunk = opts.chunk.max(1) as u64;
    let lookahead = (opts.lookahead as u64).max(chunk);
    let workers = if opts.consumer_computes {
        threads - 1
    } else {
        threads
    };
    let shared = Arc::new(Shared {
        state: Mutex::new((0, 0)),
        // one list per worker, and one for the thread of the consumer's chunks
        delivered_chunks: (0..=workers).map(|_| Mutex::new(Vec::new())).collect(),
        moved: Condvar::new(),
        quit: AtomicBool::new(false),
    });
    let positions = Arc::new(jobs.clone());
    let (tx, rx) = channel::<Message<T>>();
    let mut handles = Vec::with_capacity(workers);
    for index in 0..workers {
        let (sh, positions, compute, stop, tx) = (
            shared.clone(),
            positions.clone(),
            compute.clone(),
            stop.clone(),
            tx.clone(),
        );
        let spawned = std::thread::Builder::new()
            .name(format!("stickslip-worker-{index}"))
            .spawn(move || {
                worker(
                    index, &sh, &positions, &*compute, &stop, &tx, chunk, lookahead,
                )
            });
        match spawned {
            Ok(h) => handles.push(h),
            Err(source) => {
                give_up(&shared);
                return Err(OrderedError::Spawn { index, source });
            }
        }
    }
    drop(tx);
    // the thread that runs the consumer's chunks: a start position in, the outputs back
    let mut own = None;
    if opts.consumer_computes {
        let (request, requests) = channel::<u64>();
        let (replies, reply) = channel::<Result<Vec<T>, u64>>();
        let (sh, positions, compute, stop) = (
            shared.clone(),
            positions.clone(),
            compute.clone(),
            stop.clone(),
        );
        let spawned = std::thread::Builder::new()
            .name("stickslip-worker-own".into())
            .spawn(move || {
                while let Ok(start) = requests.recv() {
                    // the outputs this thread made and the consumer has written are dropped here
                    let done = sh.delivered_chunks[workers]
                        .lock()
                        .map(|mut d| std::mem::take(&mut *d));
                    drop(done);
                    let outs = run_chunk(&positions, &*compute, start, chunk, Some(&stop));
                    if replies.send(outs).is_err() {
                        return;
                    }
                }
            });
        match spawned {
            Ok(h) => handles.push(h),
            Err(source) => {
                give_up(&shared);
                return Err(OrderedError::Spawn {
                    index: workers,
                    source,
                });
            }
        }
        own = Some(OwnChunks {
            request,
            reply,
            index: workers,
            chunk,
            lookahead,
        });
    }
    let result = consume(jobs, opts.grace, stop, &shared, &rx, own, sink);
    give_up(&shared);
    if matches!(result, Ok(Outcome::Complete)) {
        join_all(handles);
    }
    result
}

/// The consumer's line to the thread that runs its chunks.
struct OwnChunks<T> {
    request: Sender<u64>,
    reply: Receiver<Result<Vec<T>, u64>>,
    /// Its list in [`Shared::delivered_chunks`].
    index: usize,
    chunk: u64,
    lookahead: u64,
}

/// The next chunk's first position, if one is left and within the lookahead (never waits).
fn try_take<T>(
    shared: &Shared<T>,
    stop: &AtomicBool,
    total: u64,
    chunk: u64,
    lookahead: u64,
) -> Option<u64> {
    let mut st = shared.state.lock().ok()?;
    let (next, delivered) = *st;
    if next >= total
        || next >= delivered + lookahead
        || shared.quit.load(Ordering::SeqCst)
        || stop.load(Ordering::SeqCst)
    {
        return None;
    }
    st.0 = (next + chunk).min(total);
    Some(next)
}

/// Run the jobs of the chunk at `start`: the outputs, or the id of the job that panicked.
/// With `stop`, the chunk ends early (fewer outputs) once a stop is requested.
fn run_chunk<T>(
    positions: &Positions,
    compute: &(dyn Fn(u64) -> T + Send + Sync),
    start: u64,
    chunk: u64,
    stop: Option<&AtomicBool>,
) -> Result<Vec<T>, u64> {
    let end = (start + chunk).min(positions.len());
    let mut outs = Vec::with_capacity((end - start) as usize);
    for pos in start..end {
        if stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
            break;
        }
        let id = positions.id(pos);
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| compute(id))) {
            Ok(v) => outs.push(v),
            Err(_) => return Err(id),
        }
    }
    Ok(outs)
}

fn give_up<T>(shared: &Shared<T>) {
    shared.quit.store(true, Ordering::SeqCst);
    shared.moved.notify_all();
}

fn join_all(handles: Vec<JoinHandle<()>>) {
    for h in handles {
        let _ = h.join();
    }
}

#[allow(clippy::too_many_arguments)]
fn worker<T>(
    index: usize,
    shared: &Shared<T>,
    positions: &Positions,
    compute: &(dyn Fn(u64) -> T + Send + Sync),
    stop: &AtomicBool,
    tx: &Sender<Message<T>>,
    chunk: u64,
    lookahead: u64,
) {
    let total = positions.len();
    loop {
        let done = shared.delivered_chunks[index]
            .lock()
            .map(|mut d| std::mem::take(&mut *d));
        drop(done);
        let start = {
            let Ok(mut st) = shared.state.lock() else {
                return;
            };
            loop {
                if shared.quit.load(Ordering::SeqCst) || stop.load(Ordering::SeqCst) {
                    return;
                }
                let (next, delivered) = *st;
                if next >= total {
                    return;
                }
                if next < delivered + lookahead {
                    st.0 = (next + chunk).min(total);
                    break next;
                }
                // Too far ahead of the writer: wait for it (or for a stop).
                st = match shared.moved.wait_timeout(st, Duration::from_millis(50)) {
                    Ok((g, _)) => g,
                    Err(_) => return,
                };
            }
        };
        // one message per chunk: the consumer wakes once per chunk, not once per job
        let outs = match run_chunk(positions, compute, start, chunk, None) {
            Ok(outs) => outs,
            Err(id) => {
                let _ = tx.send(Message::Panicked(id));
                return;
            }
        };
        if tx.send(Message::Done(start, outs, Some(index))).is_err() {
            return; // the consumer is gone
        }
    }
}

fn consume<T, E>(
    jobs: &Positions,
    grace: Duration,
    stop: &AtomicBool,
    shared: &Shared<T>,
    rx: &Receiver<Message<T>>,
    own: Option<OwnChunks<T>>,
    sink: &mut dyn FnMut(u64, &T) -> Result<(), E>,
) -> Result<Outcome, OrderedError<E>> {
    let total = jobs.len();
    // chunks by their first position (chunks start at multiples of the chunk size)
    let mut pending: BTreeMap<u64, (Vec<T>, Option<usize>)> = BTreeMap::new();
    let mut delivered = 0u64;
    let mut deadline: Option<Instant> = None;
    // where a chunk of the consumer's own was cut short by a stop: nothing after it can be
    // delivered, so the consumer waits for nothing beyond it
    let mut cut_at: Option<u64> = None;
    let poll = Duration::from_millis(20);
    while delivered < total {
        if deadline.is_none() && stop.load(Ordering::SeqCst) {
            deadline = Some(Instant::now() + grace);
        }
        if let Some(d) = deadline {
            let handed_out = shared.state.lock().map(|s| s.0).unwrap_or(delivered);
            let deliverable = cut_at.map_or(handed_out, |c| c.min(handed_out));
            // Everything started has been delivered, or the grace period is over.
            // (Positions past a cut are missing, not abandoned: they cannot be delivered and
            // are not waited for.)
            if delivered >= deliverable || Instant::now() >= d {
                return Ok(Outcome::Stopped {
                    delivered,
                    abandoned: deliverable.saturating_sub(delivered),
                });
            }
        }
        let message = match rx.try_recv() {
            Ok(m) => Ok(m),
            Err(_) => {
                // Nothing to write: run a chunk here if that is allowed and one is left.
                let start = own.as_ref().filter(|_| deadline.is_none()).and_then(|o| {
                    try_take(shared, stop, total, o.chunk, o.lookahead).map(|s| (o, s))
                });
                if let Some((o, start)) = start {
                    // the chunk stops between jobs once a stop is requested, and the consumer
                    // waits for it no longer than the grace period (a long job is abandoned
                    // like a worker's)
                    let reply = if o.request.send(start).is_ok() {
                        loop {
                            match o.reply.recv_timeout(poll) {
                                Ok(r) => break Some(r),
                                Err(RecvTimeoutError::Timeout) => {
                                    if deadline.is_none() && stop.load(Ordering::SeqCst) {
                                        deadline = Some(Instant::now() + grace);
                                    }
                                    if deadline.is_some_and(|d| Instant::now() >= d) {
                                        break None;
                                    }
                                }
                                Err(RecvTimeoutError::Disconnected) => {
                                    break Some(Err(jobs.id(start)));
                                }
                            }
                        }
                    } else {
                        Some(Err(jobs.id(start)))
                    };
                    match reply {
                        // the grace period is over: the check at the top of the loop ends it
                        None => continue,
                        Some(Ok(outs)) => {
                            let end = (start + o.chunk).min(total);
                            if start + (outs.len() as u64) < end {
                                cut_at = Some(start + outs.len() as u64);
                            }
                            Ok(Message::Done(start, outs, Some(o.index)))
                        }
                        Some(Err(job_id)) => Ok(Message::Panicked(job_id)),
                    }
                } else {
                    rx.recv_timeout(poll)
                }
            }
        };
        match message {
            Ok(Message::Done(pos, outs, origin)) => {
                pending.insert(pos, (outs, origin));
                deliver(jobs, shared, &mut pending, &mut delivered, sink)?;
            }
            Ok(Message::Panicked(job_id)) => return Err(OrderedError::WorkerPanic { job_id }),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                // Every worker has returned and the consumer has nothing left to run: only a
                // stop makes that happen before the end.
                let handed_out = shared.state.lock().map(|s| s.0).unwrap_or(delivered);
                let deliverable = cut_at.map_or(handed_out, |c| c.min(handed_out));
                return Ok(Outcome::Stopped {
                    delivered,
                    abandoned: deliverable.saturating_sub(delivered),
                });
            }
        }
    }
    Ok(Outcome::Complete)
}

/// Hand the chunks that are next in position order to `sink`.
fn deliver<T, E>(
    jobs: &Positions,
    shared: &Shared<T>,
    pending: &mut BTreeMap<u64, (Vec<T>, Option<usize>)>,
    delivered: &mut u64,
    sink: &mut dyn FnMut(u64, &T) -> Result<(), E>,
) -> Result<(), OrderedError<E>> {
    let before = *delivered;
    while let Some((outs, origin)) = pending.remove(delivered) {
        for v in &outs {
            sink(jobs.id(*delivered), v).map_err(OrderedError::Sink)?;
            *delivered += 1;
        }
        // each chunk goes back to the thread that made it, to be dropped there
        if let Some(Ok(mut d)) = origin.map(|w| shared.delivered_chunks[w].lock()) {
            d.push(outs);
        }
    }
    if *delivered > before {
        if let Ok(mut st) = shared.state.lock() {
            st.1 = *delivered;
        }
        shared.moved.notify_all();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    fn opts(threads: usize, chunk: usize, lookahead: usize) -> Options {
        Options {
            threads,
            chunk,
            lookahead,
            grace: Duration::from_secs(5),
            consumer_computes: false,
        }
    }

    fn collect(
        jobs: &Positions,
        o: &Options,
        compute: Arc<dyn Fn(u64) -> u64 + Send + Sync>,
    ) -> (Vec<(u64, u64)>, Outcome) {
        let stop = Arc::new(AtomicBool::new(false));
        let mut got = Vec::new();
        let mut sink = |id: u64, v: &u64| -> Result<(), ()> {
            got.push((id, *v));
            Ok(())
        };
        let out = run_ordered(jobs, o, &stop, compute, &mut sink).unwrap();
        (got, out)
    }

    #[test]
    fn positions_map_to_ids_across_ranges() {
        let p = Positions::new(&[(5, 8), (8, 8), (20, 22), (0, 1)]);
        assert_eq!(p.len(), 6);
        let ids: Vec<_> = (0..p.len()).map(|k| p.id(k)).collect();
        assert_eq!(ids, vec![5, 6, 7, 20, 21, 0]);
    }

    #[test]
    fn outputs_arrive_in_order_whatever_the_threads_and_durations() {
        let jobs = Positions::new(&[(3, 120), (500, 530)]);
        // Uneven durations so that workers finish out of order.
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(|id| {
            std::thread::sleep(Duration::from_micros((id * 7919) % 5 * 300));
            id * id
        });
        let (want, _) = collect(&jobs, &opts(1, 1, 1), compute.clone());
        assert_eq!(want.len(), 147);
        for (threads, chunk, lookahead) in [(2, 1, 4), (4, 3, 8), (16, 1, 16), (3, 7, 7)] {
            let (got, out) = collect(&jobs, &opts(threads, chunk, lookahead), compute.clone());
            assert_eq!(out, Outcome::Complete);
            assert_eq!(got, want, "threads {threads} chunk {chunk}");
        }
    }

    fn computing(threads: usize, chunk: usize, lookahead: usize) -> Options {
        Options {
            consumer_computes: true,
            ..opts(threads, chunk, lookahead)
        }
    }

    #[test]
    fn a_consumer_that_computes_gives_the_same_outputs_in_order() {
        let jobs = Positions::new(&[(3, 120), (500, 530)]);
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(|id| {
            std::thread::sleep(Duration::from_micros((id * 7919) % 5 * 300));
            id * id
        });
        let (want, _) = collect(&jobs, &opts(1, 1, 1), compute.clone());
        for (threads, chunk, lookahead) in
            [(1, 1, 1), (1, 64, 64), (2, 1, 4), (2, 5, 16), (8, 3, 8)]
        {
            let (got, out) = collect(
                &jobs,
                &computing(threads, chunk, lookahead),
                compute.clone(),
            );
            assert_eq!(out, Outcome::Complete);
            assert_eq!(got, want, "threads {threads} chunk {chunk}");
        }
    }

    #[test]
    fn a_consumer_that_computes_uses_one_thread_fewer_and_has_chunks_run_for_it() {
        let jobs = Positions::new(&[(0, 300)]);
        let seen = Arc::new(Mutex::new(std::collections::HashSet::new()));
        let s2 = seen.clone();
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(move |id| {
            let t = std::thread::current();
            s2.lock()
                .unwrap()
                .insert((t.id(), t.name().unwrap_or("").to_string()));
            std::thread::sleep(Duration::from_micros(100));
            id
        });
        let me = std::thread::current().id();
        for threads in [1, 3] {
            seen.lock().unwrap().clear();
            let (got, out) = collect(&jobs, &computing(threads, 4, 32), compute.clone());
            assert_eq!((out, got.len()), (Outcome::Complete, 300));
            let threads_seen = seen.lock().unwrap().clone();
            assert!(
                threads_seen
                    .iter()
                    .any(|(_, n)| n == "stickslip-worker-own"),
                "the consumer's chunks ran: {threads_seen:?}"
            );
            assert!(threads_seen.iter().all(|(id, _)| *id != me));
            assert!(
                threads_seen.len() <= threads,
                "{threads_seen:?} for {threads}"
            );
        }
    }

    #[test]
    fn a_stop_is_answered_within_the_grace_while_a_long_job_of_the_consumers_runs() {
        // one thread: every job runs on the consumer's behalf; job 5 takes 4 s, the stop
        // comes during it, and the run must end after the grace period (0.2 s), not after
        // the job
        let jobs = Positions::new(&[(0, 20)]);
        let stop = Arc::new(AtomicBool::new(false));
        let s2 = stop.clone();
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(move |id| {
            if id == 5 {
                s2.store(true, Ordering::SeqCst);
                std::thread::sleep(Duration::from_secs(4));
            }
            id
        });
        let mut got = Vec::new();
        let mut sink = |id: u64, _v: &u64| -> Result<(), ()> {
            got.push(id);
            Ok(())
        };
        let o = Options {
            grace: Duration::from_millis(200),
            ..computing(1, 1, 4)
        };
        let t0 = Instant::now();
        let out = run_ordered(&jobs, &o, &stop, compute, &mut sink).unwrap();
        let waited = t0.elapsed();
        assert!(waited < Duration::from_secs(2), "{waited:?}");
        assert_eq!(
            out,
            Outcome::Stopped {
                delivered: 5,
                abandoned: 1
            }
        );
        assert_eq!(got, (0..5).collect::<Vec<_>>());
    }

    /// An output that records whether it is dropped on the thread that made it.
    struct Tagged {
        made_on: std::thread::ThreadId,
        foreign_drops: Arc<AtomicUsize>,
    }

    impl Drop for Tagged {
        fn drop(&mut self) {
            if std::thread::current().id() != self.made_on {
                self.foreign_drops.fetch_add(1, Ordering::SeqCst);
            }
        }
    }

    #[test]
    fn every_output_is_dropped_on_the_thread_that_made_it() {
        let jobs = Positions::new(&[(0, 2000)]);
        for o in [opts(3, 4, 64), computing(3, 4, 64), computing(1, 8, 64)] {
            let foreign = Arc::new(AtomicUsize::new(0));
            let f2 = foreign.clone();
            let compute: Arc<dyn Fn(u64) -> Tagged + Send + Sync> = Arc::new(move |_| Tagged {
                made_on: std::thread::current().id(),
                foreign_drops: f2.clone(),
            });
            let stop = Arc::new(AtomicBool::new(false));
            let (mut n, mut during_run) = (0, usize::MAX);
            let f3 = foreign.clone();
            let mut sink = |_id: u64, _v: &Tagged| -> Result<(), ()> {
                n += 1;
                if n == 2000 {
                    during_run = f3.load(Ordering::SeqCst);
                }
                Ok(())
            };
            let out = run_ordered(&jobs, &o, &stop, compute, &mut sink).unwrap();
            assert_eq!((out, n), (Outcome::Complete, 2000));
            // what is still in a worker's list at the end is dropped with `Shared`, on
            // whichever thread lets go of it last: count the drops until the last output
            assert_eq!(during_run, 0, "{o:?}");
        }
    }

    #[test]
    fn a_panic_in_the_consumers_own_chunk_is_an_error() {
        let jobs = Positions::new(&[(0, 20)]);
        let stop = Arc::new(AtomicBool::new(false));
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(|id| {
            assert!(id != 5, "boom");
            id
        });
        let mut sink = |_id: u64, _v: &u64| -> Result<(), ()> { Ok(()) };
        let err = run_ordered(&jobs, &computing(1, 2, 4), &stop, compute, &mut sink).unwrap_err();
        assert!(matches!(err, OrderedError::WorkerPanic { job_id: 5 }));
    }

    #[test]
    fn a_stop_with_a_computing_consumer_delivers_a_prefix() {
        let jobs = Positions::new(&[(0, 1000)]);
        for threads in [1, 2] {
            let stop = Arc::new(AtomicBool::new(false));
            let s2 = stop.clone();
            let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(move |id| {
                if id == 40 {
                    s2.store(true, Ordering::SeqCst);
                }
                std::thread::sleep(Duration::from_micros(300));
                id
            });
            let mut got = Vec::new();
            let mut sink = |id: u64, _v: &u64| -> Result<(), ()> {
                got.push(id);
                Ok(())
            };
            let out =
                run_ordered(&jobs, &computing(threads, 4, 16), &stop, compute, &mut sink).unwrap();
            let Outcome::Stopped { delivered, .. } = out else {
                panic!("not stopped: {out:?}");
            };
            // the consumer's chunk beside the one with job 40 stops between jobs as well, so
            // the prefix may end a little before 40 (but not before the lookahead's reach)
            assert!((40 - 16..80).contains(&delivered), "delivered {delivered}");
            assert_eq!(got, (0..delivered).collect::<Vec<_>>());
        }
    }

    #[test]
    fn a_stop_cuts_the_consumers_own_chunk_short() {
        // 64 jobs of 50 ms in one chunk on the consumer alone: a stop after job 3 must not
        // wait for the other 60 (3 s)
        let jobs = Positions::new(&[(0, 64)]);
        let stop = Arc::new(AtomicBool::new(false));
        let s2 = stop.clone();
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(move |id| {
            std::thread::sleep(Duration::from_millis(50));
            if id == 3 {
                s2.store(true, Ordering::SeqCst);
            }
            id
        });
        let mut got = Vec::new();
        let mut sink = |id: u64, _v: &u64| -> Result<(), ()> {
            got.push(id);
            Ok(())
        };
        let t0 = Instant::now();
        let out = run_ordered(&jobs, &computing(1, 64, 64), &stop, compute, &mut sink).unwrap();
        assert!(t0.elapsed() < Duration::from_secs(1), "{:?}", t0.elapsed());
        assert_eq!(
            out,
            Outcome::Stopped {
                delivered: 4,
                abandoned: 0
            },
            "the 60 jobs after the cut were never run: missing, not abandoned"
        );
        assert_eq!(got, vec![0, 1, 2, 3]);
    }

    #[test]
    fn workers_never_run_further_ahead_than_the_lookahead() {
        let jobs = Positions::new(&[(0, 400)]);
        let delivered = Arc::new(AtomicUsize::new(0));
        let worst = Arc::new(AtomicUsize::new(0));
        let (d, w) = (delivered.clone(), worst.clone());
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(move |id| {
            let ahead = (id as usize + 1).saturating_sub(d.load(Ordering::SeqCst));
            w.fetch_max(ahead, Ordering::SeqCst);
            id
        });
        let stop = Arc::new(AtomicBool::new(false));
        let mut sink = |_id: u64, _v: &u64| -> Result<(), ()> {
            std::thread::sleep(Duration::from_micros(200)); // a slow writer
            delivered.fetch_add(1, Ordering::SeqCst);
            Ok(())
        };
        let o = opts(4, 2, 10);
        let out = run_ordered(&jobs, &o, &stop, compute, &mut sink).unwrap();
        assert_eq!(out, Outcome::Complete);
        // A chunk starts below delivered + lookahead and spans `chunk` positions.
        let bound = o.lookahead + o.chunk;
        let seen = worst.load(Ordering::SeqCst);
        assert!(seen <= bound, "ran {seen} ahead, bound {bound}");
        assert!(seen > 1, "the workers did run ahead ({seen})");
    }

    #[test]
    fn a_slow_job_does_not_idle_the_other_workers() {
        // Job 0 finishes only once the 60 jobs after it are done: with a window of
        // consecutive jobs and a barrier between windows it would wait in vain (and give up
        // after 10 s); with continuous hand-out the second worker runs all of them meanwhile.
        let jobs = Positions::new(&[(0, 61)]);
        let short_done = Arc::new(AtomicUsize::new(0));
        let d = short_done.clone();
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(move |id| {
            if id == 0 {
                let t0 = Instant::now();
                while d.load(Ordering::SeqCst) < 60 && t0.elapsed() < Duration::from_secs(10) {
                    std::thread::sleep(Duration::from_millis(1));
                }
                d.load(Ordering::SeqCst) as u64
            } else {
                d.fetch_add(1, Ordering::SeqCst);
                id
            }
        });
        let (got, out) = collect(&jobs, &opts(2, 1, 64), compute);
        assert_eq!(out, Outcome::Complete);
        assert_eq!(got[0], (0, 60), "the short jobs ran while the long one did");
        assert_eq!(got.len(), 61);
    }

    #[test]
    fn a_stop_delivers_a_prefix_of_what_was_started() {
        let jobs = Positions::new(&[(0, 1000)]);
        let stop = Arc::new(AtomicBool::new(false));
        let s2 = stop.clone();
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(move |id| {
            if id == 40 {
                s2.store(true, Ordering::SeqCst);
            }
            std::thread::sleep(Duration::from_millis(1));
            id
        });
        let mut got = Vec::new();
        let mut sink = |id: u64, _v: &u64| -> Result<(), ()> {
            got.push(id);
            Ok(())
        };
        let out = run_ordered(&jobs, &opts(3, 1, 8), &stop, compute, &mut sink).unwrap();
        let Outcome::Stopped {
            delivered,
            abandoned,
        } = out
        else {
            panic!("not stopped: {out:?}");
        };
        assert_eq!(abandoned, 0, "the grace period was long enough");
        assert!((41..60).contains(&delivered), "delivered {delivered}");
        assert_eq!(got, (0..delivered).collect::<Vec<_>>());
    }

    #[test]
    fn the_grace_period_bounds_the_wait_for_a_slow_job() {
        let jobs = Positions::new(&[(0, 10)]);
        let stop = Arc::new(AtomicBool::new(false));
        let s2 = stop.clone();
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(move |id| {
            if id == 2 {
                s2.store(true, Ordering::SeqCst);
                std::thread::sleep(Duration::from_secs(3));
            }
            id
        });
        let mut got = Vec::new();
        let mut sink = |id: u64, _v: &u64| -> Result<(), ()> {
            got.push(id);
            Ok(())
        };
        let o = Options {
            grace: Duration::from_millis(100),
            ..opts(2, 1, 4)
        };
        let t0 = Instant::now();
        let out = run_ordered(&jobs, &o, &stop, compute, &mut sink).unwrap();
        assert!(t0.elapsed() < Duration::from_secs(2));
        let Outcome::Stopped { delivered, .. } = out else {
            panic!("not stopped: {out:?}");
        };
        assert_eq!(
            delivered, 2,
            "jobs 0 and 1 are saved, job 2 is still running"
        );
        assert_eq!(got, vec![0, 1]);
    }

    #[test]
    fn a_sink_error_stops_the_run() {
        let jobs = Positions::new(&[(0, 10_000)]);
        let stop = Arc::new(AtomicBool::new(false));
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(|id| id);
        let mut sink = |id: u64, _v: &u64| -> Result<(), String> {
            if id == 17 {
                Err("disk full".into())
            } else {
                Ok(())
            }
        };
        let err = run_ordered(&jobs, &opts(2, 4, 16), &stop, compute, &mut sink).unwrap_err();
        assert!(matches!(err, OrderedError::Sink(ref m) if m == "disk full"));
    }

    #[test]
    fn a_panic_outside_the_job_guard_is_an_error_not_a_hang() {
        let jobs = Positions::new(&[(0, 20)]);
        let stop = Arc::new(AtomicBool::new(false));
        let compute: Arc<dyn Fn(u64) -> u64 + Send + Sync> = Arc::new(|id| {
            assert!(id != 5, "boom");
            id
        });
        let mut sink = |_id: u64, _v: &u64| -> Result<(), ()> { Ok(()) };
        let err = run_ordered(&jobs, &opts(2, 1, 4), &stop, compute, &mut sink).unwrap_err();
        assert!(matches!(err, OrderedError::WorkerPanic { job_id: 5 }));
    }
}
