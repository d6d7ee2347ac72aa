//! The transport of a decomposed run, as one interface.
//!
//! Every rank calls the same operations in the same order (the run loop is the same program on
//! every rank), so messages between two ranks are matched by their order, as MPI's
//! non-overtaking rule matches them. Values travel as `f64`; integers are sent as their bits
//! ([`f64::from_bits`]), which every transport here moves unchanged.

mod local;
#[cfg(feature = "mpi")]
pub mod mpi;

pub use local::LocalRanks;

use thiserror::Error;

/// A failure of the transport.
#[derive(Debug, Error)]
pub enum CommError {
    /// A rank stopped before the others (an in-process rank's thread ended or panicked).
    #[error("rank {rank} stopped while rank {me} was waiting for it")]
    PeerGone {
        /// The rank that stopped.
        rank: usize,
        /// The rank that noticed.
        me: usize,
    },
    /// A message had another length than the receiver expected.
    #[error("rank {me} expected {expected} values from rank {rank}, got {got}")]
    Length {
        /// The sender.
        rank: usize,
        /// The receiver.
        me: usize,
        /// Values expected.
        expected: usize,
        /// Values received.
        got: usize,
    },
}

/// What a decomposed run needs of its transport. All operations but [`Comm::rank`] and
/// [`Comm::size`] are collective or pairwise: every rank of the run must call them in the same
/// order.
pub trait Comm {
    /// This rank, `0..size`.
    fn rank(&self) -> usize;

    /// Number of ranks (>= 1).
    fn size(&self) -> usize;

    /// Sends `send` to rank `dest` and receives `recv.len()` values from rank `source` into
    /// `recv`; either side may be absent (an edge of a non-periodic decomposition). Never
    /// deadlocks when every rank shifts in the same direction at once.
    fn shift(
        &self,
        dest: Option<usize>,
        send: &[f64],
        source: Option<usize>,
        recv: &mut [f64],
    ) -> Result<(), CommError>;

    /// Gathers every rank's `send` on `root`, in rank order (lengths may differ); `None` on
    /// the other ranks.
    fn gather(&self, root: usize, send: &[f64]) -> Result<Option<Vec<Vec<f64>>>, CommError>;

    /// Replaces `data` on every rank by `root`'s.
    fn broadcast(&self, root: usize, data: &mut Vec<f64>) -> Result<(), CommError>;

    /// Replaces every element of `values` by its minimum over the ranks.
    fn all_min(&self, values: &mut [u64]) -> Result<(), CommError>;

    /// Whether every rank passed `true`.
    fn all_true(&self, ok: bool) -> Result<bool, CommError> {
        let mut v = [u64::from(ok)];
        self.all_min(&mut v)?;
        Ok(v[0] == 1)
    }
}

/// A run of one rank: every operation is local.
#[derive(Debug, Clone, Copy, Default)]
pub struct SingleRank;

impl Comm for SingleRank {
    fn rank(&self) -> usize {
        0
    }

    fn size(&self) -> usize {
        1
    }

    fn shift(
        &self,
        dest: Option<usize>,
        send: &[f64],
        source: Option<usize>,
        recv: &mut [f64],
    ) -> Result<(), CommError> {
        match (dest, source) {
            (Some(_), Some(_)) if send.len() == recv.len() => {
                recv.copy_from_slice(send);
                Ok(())
            }
            (Some(_), Some(_)) => Err(CommError::Length {
                rank: 0,
                me: 0,
                expected: recv.len(),
                got: send.len(),
            }),
            _ => Ok(()),
        }
    }

    fn gather(&self, _root: usize, send: &[f64]) -> Result<Option<Vec<Vec<f64>>>, CommError> {
        Ok(Some(vec![send.to_vec()]))
    }

    fn broadcast(&self, _root: usize, _data: &mut Vec<f64>) -> Result<(), CommError> {
        Ok(())
    }

    fn all_min(&self, _values: &mut [u64]) -> Result<(), CommError> {
        Ok(())
    }
}
