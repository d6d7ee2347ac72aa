//! The ranks this process runs with: one, or with the cargo feature `mpi` the processes
//! `mpirun -np N` started (rsmpi over OpenMPI; a binary with the feature started without
//! `mpirun` is one rank).

use quicksand_parallel::Comm;

/// This process's communicator, and the MPI environment it needs kept alive.
pub struct Ranks {
    #[cfg(feature = "mpi")]
    comm: Option<quicksand_parallel::comm::mpi::MpiComm>,
    #[cfg(feature = "mpi")]
    _universe: Option<mpi::environment::Universe>,
}

impl Ranks {
    /// Starts MPI where the binary has it.
    pub fn init() -> Self {
        #[cfg(feature = "mpi")]
        {
            let universe = mpi::initialize();
            let comm = universe
                .as_ref()
                .map(quicksand_parallel::comm::mpi::MpiComm::world);
            Self {
                comm,
                _universe: universe,
            }
        }
        #[cfg(not(feature = "mpi"))]
        Self {}
    }

    /// The communicator of the run.
    pub fn comm(&self) -> &dyn Comm {
        #[cfg(feature = "mpi")]
        if let Some(c) = &self.comm {
            return c;
        }
        &quicksand_parallel::SingleRank
    }

    /// Ends every rank at once (after a panic on this one, which the others cannot learn of).
    pub fn abort_all() {
        #[cfg(feature = "mpi")]
        quicksand_parallel::comm::mpi::abort_world(101);
    }

    /// The number of processes a launcher (`mpirun`, `srun`) started this one among, as its
    /// environment says (Open MPI's and MPICH's variables); `None` when started alone.
    pub fn launched_with() -> Option<(usize, usize)> {
        let var = |names: &[&str]| {
            names
                .iter()
                .find_map(|n| std::env::var(n).ok()?.parse::<usize>().ok())
        };
        let size = var(&["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"])?;
        let rank = var(&["OMPI_COMM_WORLD_RANK", "PMI_RANK"]).unwrap_or(0);
        (size > 1).then_some((rank, size))
    }

    /// Whether this binary speaks MPI.
    pub fn has_mpi() -> bool {
        cfg!(feature = "mpi")
    }

    /// Gives each rank its share of this node's cores for its threads (unless
    /// `RAYON_NUM_THREADS` says otherwise): Open MPI tells how many ranks share the node.
    pub fn share_cores(&self) {
        let size = self.comm().size();
        if size <= 1 || std::env::var_os("RAYON_NUM_THREADS").is_some() {
            return;
        }
        let on_node = std::env::var("OMPI_COMM_WORLD_LOCAL_SIZE")
            .ok()
            .and_then(|v| v.parse::<usize>().ok())
            .unwrap_or(size)
            .max(1);
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        // A pool already built (it cannot be) only keeps its size.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads((cores / on_node).max(1))
            .build_global();
    }
}
