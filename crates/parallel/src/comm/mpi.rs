//! The ranks of an MPI run (`mpirun -np N quicksand run ...`), through rsmpi over the
//! system's OpenMPI. MPI reports its own errors by aborting the job (its default error
//! handler), so these operations only fail on lengths.

use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

use super::{Comm, CommError};

/// `MPI_COMM_WORLD` of an initialised MPI environment.
pub struct MpiComm {
    world: SimpleCommunicator,
}

impl MpiComm {
    /// The world communicator of `universe` (which must outlive every use).
    pub fn world(universe: &mpi::environment::Universe) -> Self {
        Self {
            world: universe.world(),
        }
    }

    /// Ends every rank of the job with exit code `code` (after a failure on this rank that
    /// the others cannot learn of, e.g. a panic): no rank is left waiting.
    pub fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }
}

fn rank_of(r: usize) -> i32 {
    i32::try_from(r).unwrap_or(i32::MAX)
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn shift(
        &self,
        dest: Option<usize>,
        send: &[f64],
        source: Option<usize>,
        recv: &mut [f64],
    ) -> Result<(), CommError> {
        match (dest, source) {
            (Some(d), Some(s)) => {
                let status = mpi::point_to_point::send_receive_into(
                    send,
                    &self.world.process_at_rank(rank_of(d)),
                    recv,
                    &self.world.process_at_rank(rank_of(s)),
                );
                let got = status.count(f64::equivalent_datatype()) as usize;
                if got != recv.len() {
                    return Err(CommError::Length {
                        rank: s,
                        me: self.rank(),
                        expected: recv.len(),
                        got,
                    });
                }
            }
            (Some(d), None) => self.world.process_at_rank(rank_of(d)).send(send),
            (None, Some(s)) => {
                let status = self.world.process_at_rank(rank_of(s)).receive_into(recv);
                let got = status.count(f64::equivalent_datatype()) as usize;
                if got != recv.len() {
                    return Err(CommError::Length {
                        rank: s,
                        me: self.rank(),
                        expected: recv.len(),
                        got,
                    });
                }
            }
            (None, None) => {}
        }
        Ok(())
    }

    fn gather(&self, root: usize, send: &[f64]) -> Result<Option<Vec<Vec<f64>>>, CommError> {
        let me = self.rank();
        if me != root {
            self.world.process_at_rank(rank_of(root)).send(send);
            return Ok(None);
        }
        let all = (0..self.size())
            .map(|r| {
                if r == root {
                    send.to_vec()
                } else {
                    self.world
                        .process_at_rank(rank_of(r))
                        .receive_vec::<f64>()
                        .0
                }
            })
            .collect();
        Ok(Some(all))
    }

    fn broadcast(&self, root: usize, data: &mut Vec<f64>) -> Result<(), CommError> {
        let root = self.world.process_at_rank(rank_of(root));
        let mut len = data.len() as u64;
        root.broadcast_into(&mut len);
        data.resize(len as usize, 0.0);
        root.broadcast_into(&mut data[..]);
        Ok(())
    }

    fn all_min(&self, values: &mut [u64]) -> Result<(), CommError> {
        let mine = values.to_vec();
        self.world
            .all_reduce_into(&mine[..], values, SystemOperation::min());
        Ok(())
    }
}

/// Ends every rank of the MPI job with exit code `code`, from anywhere (a panic hook): no
/// rank is left waiting for one that failed.
pub fn abort_world(code: i32) {
    if mpi::environment::is_initialized() && !mpi::environment::is_finalized() {
        SimpleCommunicator::world().abort(code);
    }
}
