//! Where the walks of a training iteration run: this process's threads, or — with the
//! `mpi` cargo feature, under `mpirun` — spread over the ranks of an MPI job.
//!
//! [`Cluster::map`] runs a list of independent jobs and returns every result, in job
//! order, on every rank: job j runs on rank j mod K (on that rank's rayon threads), and
//! the results travel as exact bytes ([`Wire`]), so every rank continues from the same
//! numbers as a single process would and the run is bit-identical for any K and thread
//! count. Rank 0 owns the run directory; [`Cluster::share`] hands its values to the
//! others.

use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

/// A value that travels between ranks as bytes, exactly (floats by their bits).
pub trait Wire: Sized {
    /// Appends the encoding.
    fn put(&self, out: &mut Vec<u8>);
    /// Reads one value from the front of `input`, advancing it; `None` if malformed.
    fn take(input: &mut &[u8]) -> Option<Self>;
}

fn take_bytes<'a>(input: &mut &'a [u8], n: usize) -> Option<&'a [u8]> {
    if input.len() < n {
        return None;
    }
    let (head, rest) = input.split_at(n);
    *input = rest;
    Some(head)
}

impl Wire for u64 {
    fn put(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some(u64::from_le_bytes(take_bytes(input, 8)?.try_into().ok()?))
    }
}

impl Wire for usize {
    fn put(&self, out: &mut Vec<u8>) {
        (*self as u64).put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        usize::try_from(u64::take(input)?).ok()
    }
}

impl Wire for f64 {
    fn put(&self, out: &mut Vec<u8>) {
        self.to_bits().put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some(f64::from_bits(u64::take(input)?))
    }
}

impl Wire for bool {
    fn put(&self, out: &mut Vec<u8>) {
        out.push(u8::from(*self));
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        match take_bytes(input, 1)?[0] {
            0 => Some(false),
            1 => Some(true),
            _ => None,
        }
    }
}

impl Wire for String {
    fn put(&self, out: &mut Vec<u8>) {
        self.len().put(out);
        out.extend_from_slice(self.as_bytes());
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let n = usize::take(input)?;
        String::from_utf8(take_bytes(input, n)?.to_vec()).ok()
    }
}

impl<T: Wire> Wire for Vec<T> {
    fn put(&self, out: &mut Vec<u8>) {
        self.len().put(out);
        for x in self {
            x.put(out);
        }
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let n = usize::take(input)?;
        // Each element takes at least one byte: a corrupt length cannot allocate wildly.
        if n > input.len() {
            return None;
        }
        (0..n).map(|_| T::take(input)).collect()
    }
}

impl<const N: usize> Wire for [f64; N] {
    fn put(&self, out: &mut Vec<u8>) {
        for x in self {
            x.put(out);
        }
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let mut a = [0.0; N];
        for x in &mut a {
            *x = f64::take(input)?;
        }
        Some(a)
    }
}

impl<A: Wire, B: Wire> Wire for (A, B) {
    fn put(&self, out: &mut Vec<u8>) {
        self.0.put(out);
        self.1.put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some((A::take(input)?, B::take(input)?))
    }
}

impl Wire for () {
    fn put(&self, _: &mut Vec<u8>) {}
    fn take(_: &mut &[u8]) -> Option<Self> {
        Some(())
    }
}

impl<T: Wire> Wire for Option<T> {
    fn put(&self, out: &mut Vec<u8>) {
        self.is_some().put(out);
        if let Some(v) = self {
            v.put(out);
        }
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some(if bool::take(input)? { Some(T::take(input)?) } else { None })
    }
}

impl<T: Wire> Wire for Result<T, String> {
    fn put(&self, out: &mut Vec<u8>) {
        match self {
            Ok(v) => {
                true.put(out);
                v.put(out);
            }
            Err(e) => {
                false.put(out);
                e.put(out);
            }
        }
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some(if bool::take(input)? { Ok(T::take(input)?) } else { Err(String::take(input)?) })
    }
}

/// This process alone, or one rank of an MPI job.
pub struct Cluster {
    backend: Backend,
    pool: Option<rayon::ThreadPool>,
    sent_bytes: AtomicU64,
}

enum Backend {
    Local,
    #[cfg(feature = "mpi")]
    Mpi(mpi_backend::Mpi),
}

impl Cluster {
    /// This process alone: jobs run on the current rayon pool.
    pub fn local() -> Self {
        Self { backend: Backend::Local, pool: None, sent_bytes: AtomicU64::new(0) }
    }

    /// The same, with this process's share of the jobs on `pool` (instead of the current
    /// rayon pool). MPI is only ever called from the thread that calls [`Cluster::map`].
    pub fn with_pool(mut self, pool: rayon::ThreadPool) -> Self {
        self.pool = Some(pool);
        self
    }

    /// Runs `f` on this rank's pool (the current rayon pool without one).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }

    /// Threads per rank for the jobs.
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or_else(rayon::current_num_threads, |p| p.current_num_threads())
    }

    fn parallel<T, F>(&self, jobs: Vec<usize>, job: &F) -> Vec<T>
    where
        T: Send,
        F: Fn(usize) -> T + Sync,
    {
        let run = || jobs.into_par_iter().map(job).collect();
        match &self.pool {
            Some(p) => p.install(run),
            None => run(),
        }
    }

    /// The MPI job this process was started in (`mpirun -n K …`; a plain start is a job of
    /// one). `None` if MPI cannot be initialised (or was already).
    #[cfg(feature = "mpi")]
    pub fn mpi() -> Option<Self> {
        Some(Self { backend: Backend::Mpi(mpi_backend::Mpi::init()?), pool: None, sent_bytes: AtomicU64::new(0) })
    }

    /// This process's rank (0 alone).
    pub fn rank(&self) -> usize {
        match &self.backend {
            Backend::Local => 0,
            #[cfg(feature = "mpi")]
            Backend::Mpi(m) => m.rank,
        }
    }

    /// The number of ranks (1 alone).
    pub fn size(&self) -> usize {
        match &self.backend {
            Backend::Local => 1,
            #[cfg(feature = "mpi")]
            Backend::Mpi(m) => m.size,
        }
    }

    /// True on the rank that owns files and the terminal (rank 0).
    pub fn is_root(&self) -> bool {
        self.rank() == 0
    }

    /// Bytes this rank has sent to the others so far.
    pub fn sent_bytes(&self) -> u64 {
        self.sent_bytes.load(Ordering::Relaxed)
    }

    /// Runs `job(j)` for every j < n and returns the results in job order, on every rank.
    /// Alone, the jobs run on the current rayon pool; in an MPI job, rank r runs the jobs
    /// j ≡ r (mod K) on its pool and the ranks exchange their results.
    pub fn map<T, F>(&self, n: usize, job: F) -> Vec<T>
    where
        T: Wire + Send,
        F: Fn(usize) -> T + Sync,
    {
        match &self.backend {
            Backend::Local => self.parallel((0..n).collect(), &job),
            #[cfg(feature = "mpi")]
            Backend::Mpi(m) => {
                let (rank, size) = (m.rank, m.size);
                let mine: Vec<T> = self.parallel((rank..n).step_by(size).collect(), &job);
                let mut bytes = Vec::new();
                for r in &mine {
                    r.put(&mut bytes);
                }
                self.sent_bytes.fetch_add(bytes.len() as u64 * (size as u64 - 1), Ordering::Relaxed);
                let all = m.all_gather(&bytes);
                let mut per_rank: Vec<std::vec::IntoIter<T>> = all
                    .iter()
                    .enumerate()
                    .map(|(r, part)| {
                        let count = (r..n).step_by(size).count();
                        let mut input: &[u8] = part;
                        let values: Option<Vec<T>> = (0..count).map(|_| T::take(&mut input)).collect();
                        match values {
                            Some(v) if input.is_empty() => v.into_iter(),
                            _ => m.abort(&format!("rank {r} sent results that do not decode")),
                        }
                    })
                    .collect();
                (0..n)
                    .map(|j| match per_rank[j % size].next() {
                        Some(v) => v,
                        None => m.abort("a result is missing"),
                    })
                    .collect()
            }
        }
    }

    /// Rank 0's `value` on every rank (rank 0 passes `Some`, the others `None`; alone the
    /// value is returned). A malformed message ends the job.
    pub fn share<T: Wire>(&self, value: Option<T>) -> T {
        match &self.backend {
            Backend::Local => match value {
                Some(v) => v,
                None => panic!("Cluster::share: the root gives the value"),
            },
            #[cfg(feature = "mpi")]
            Backend::Mpi(m) => {
                let mut bytes = Vec::new();
                if let Some(v) = &value {
                    v.put(&mut bytes);
                    self.sent_bytes.fetch_add(bytes.len() as u64 * (m.size as u64 - 1), Ordering::Relaxed);
                }
                let bytes = m.broadcast(bytes);
                let mut input: &[u8] = &bytes;
                match T::take(&mut input) {
                    Some(v) if input.is_empty() => v,
                    _ => m.abort("rank 0 sent a value that does not decode"),
                }
            }
        }
    }

    /// Ends the whole job after an error on this rank (never leaving the other ranks
    /// waiting); alone, returns and the caller exits normally.
    pub fn abort_on_error(&self, message: &str) {
        match &self.backend {
            Backend::Local => {
                let _ = message;
            }
            #[cfg(feature = "mpi")]
            Backend::Mpi(m) => m.abort(message),
        }
    }
}

#[cfg(feature = "mpi")]
mod mpi_backend {
    use mpi::Count;
    use mpi::datatype::PartitionMut;
    use mpi::environment::Universe;
    use mpi::topology::SimpleCommunicator;
    use mpi::traits::*;

    pub(super) struct Mpi {
        // Dropping the universe finalises MPI: it lives as long as the cluster.
        _universe: Universe,
        world: SimpleCommunicator,
        pub(super) rank: usize,
        pub(super) size: usize,
    }

    impl Mpi {
        pub(super) fn init() -> Option<Self> {
            // Only the main thread calls MPI; rayon's workers only compute.
            let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Funneled)?;
            let world = universe.world();
            let (rank, size) = (world.rank() as usize, world.size() as usize);
            Some(Self { _universe: universe, world, rank, size })
        }

        pub(super) fn all_gather(&self, bytes: &[u8]) -> Vec<Vec<u8>> {
            let len = bytes.len() as Count;
            let mut counts = vec![0 as Count; self.size];
            self.world.all_gather_into(&len, &mut counts[..]);
            let displs: Vec<Count> = counts
                .iter()
                .scan(0, |acc, &c| {
                    let d = *acc;
                    *acc += c;
                    Some(d)
                })
                .collect();
            let total: usize = counts.iter().map(|&c| c as usize).sum();
            let mut buf = vec![0u8; total];
            {
                let mut partition = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
                self.world.all_gather_varcount_into(bytes, &mut partition);
            }
            counts.iter().zip(&displs).map(|(&c, &d)| buf[d as usize..(d + c) as usize].to_vec()).collect()
        }

        pub(super) fn broadcast(&self, mut bytes: Vec<u8>) -> Vec<u8> {
            let root = self.world.process_at_rank(0);
            let mut len = bytes.len() as u64;
            root.broadcast_into(&mut len);
            bytes.resize(len as usize, 0);
            root.broadcast_into(&mut bytes[..]);
            bytes
        }

        pub(super) fn abort(&self, message: &str) -> ! {
            eprintln!("spotdog (rank {} of {}): {message}", self.rank, self.size);
            self.world.abort(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Nested = Vec<(f64, (u64, Vec<[f64; 3]>))>;

    #[test]
    fn values_travel_exactly() {
        let v: Nested =
            vec![(-0.0, (7, vec![[f64::MIN_POSITIVE, 1e-310, f64::NAN]])), (f64::INFINITY, (u64::MAX, vec![]))];
        let mut bytes = Vec::new();
        v.put(&mut bytes);
        let mut input: &[u8] = &bytes;
        let back = Nested::take(&mut input).unwrap();
        assert!(input.is_empty());
        let bits = |v: &Nested| -> Vec<u64> {
            v.iter()
                .flat_map(|(a, (b, c))| {
                    std::iter::once(a.to_bits()).chain([*b]).chain(c.iter().flatten().map(|x| x.to_bits()))
                })
                .collect()
        };
        assert_eq!(bits(&v), bits(&back));
        let r: Result<u64, String> = Err("rank 1: no robot".into());
        let mut bytes = Vec::new();
        r.put(&mut bytes);
        assert_eq!(Result::<u64, String>::take(&mut &bytes[..]), Some(r));
        // Truncated input is refused, not misread.
        assert_eq!(Vec::<f64>::take(&mut &bytes[..3]), None);
    }

    #[test]
    fn alone_map_keeps_job_order() {
        let c = Cluster::local();
        assert_eq!(c.map(10, |j| j as u64 * 3), (0..10).map(|j| j * 3).collect::<Vec<u64>>());
        assert_eq!((c.rank(), c.size(), c.is_root()), (0, 1, true));
        assert_eq!(c.share(Some(5u64)), 5);
    }
}
