//! One rank's slab of the fluid lattice.
//!
//! A slab is an ordinary [`LatticeD3Q15`] holding the rank's planes and, on each side it
//! shares with another rank, [`HALO_PLANES`] planes copied from that rank and outside them a
//! seal plane of resting obstacle cells ([`crate::slabs::SEAL_PLANES`]), never exchanged. Its
//! faces are the whole lattice's, except that a shared side is a no-slip face in the slab's
//! own lattice. The seal keeps that face's general-path cells out of the kernel: the last
//! halo plane bounces off the seal on the vector path, which is what the face would have done
//! to it, and what it computes wrongly stays in the halo as before. (With the face's cells on
//! the general path a 64-plane slab stepped at 0.7 of the rate of a periodic box.)
//!
//! **Why this keeps every owned cell exact.** In the AA pattern (`quicksand_lbm::kernel::aa`)
//! the even step touches only a cell's own slots, and the odd step reads and writes exactly the
//! slots of the cell and its neighbours that belong to it. Start a pair with every plane of
//! the slab, halos included, exact. The even step keeps them all exact. In the odd step every
//! plane but the outermost halo one reads exact slots, so its writes are exact; the outermost
//! halo plane, missing its outer neighbour, writes wrong values into itself and into the
//! slots of the next plane in that belong to it. So after the pair the planes from the second
//! one in are exact, and copying the two halo planes from their owners makes the whole slab
//! exact again. Every owned cell computes with the values the undivided lattice has, with the
//! same row length and so the same vector lanes: bit for bit the same result.
//!
//! **Moving bodies.** A slab keeps the bodies' owner map and kinematics of the lattice it was
//! cut from, and computes their links' geometry in the whole lattice's node coordinates
//! (`Lattice::set_slab_geometry`), so its moving-wall and interpolated links are those of the
//! undivided lattice too. Bodies re-mapped every step pair ([`FluidSlab::cover_cells`]) need
//! three halo planes (`slabs::MOVING_BODY_HALO_PLANES`): a cell a body uncovers is refilled
//! from its neighbours, so the outermost halo plane's refills are wrong too. The sums over the
//! whole lattice (the covering rule's mass balance and impulses, the injected mass, the
//! bodies' loads) are gathered and added in the undivided lattice's order.
//!
//! The halos travel once per step pair (all 15 populations of the halo planes each way). The
//! guard, the covering, the loads and the gathering of the whole lattice on one rank for
//! outputs and checkpoints are collective: every rank calls them at the same steps.

use std::ops::Range;

use quicksand_lbm::body::NO_BODY;
use quicksand_lbm::guard::{first_unstable, Instability};
use quicksand_lbm::lattice::pairwise_sum;
use quicksand_lbm::{
    BodyLoad, CoverMass, CoverTotals, Dims, FaceBoundary, LatticeConfig, LatticeD3Q15,
    LatticeSnapshot, Periods,
};

use crate::comm::Comm;
use crate::slabs::{SlabPartition, HALO_PLANES, SEAL_PLANES};
use crate::ParallelError;

const Q: usize = 15;

/// One rank's planes of the lattice with their halos.
pub struct FluidSlab {
    lattice: LatticeD3Q15,
    global: Dims,
    owned: Range<usize>,
    /// Halo planes below and above the owned ones (0 or `width`).
    halo: [usize; 2],
    /// Halo planes per shared side (the partition's).
    width: usize,
    /// The whole lattice's plane of each of the slab's planes.
    planes: Vec<usize>,
    /// Fluid cells of the whole lattice (as of the last covering).
    fluid_total: usize,
    below: Option<usize>,
    above: Option<usize>,
    send: Vec<f64>,
    recv: Vec<f64>,
    /// The covering map with the seal planes kept free of bodies.
    cover: Vec<u32>,
    /// Wall-clock time spent in halo exchanges (s), waiting for the neighbours included.
    exchange_s: f64,
}

impl FluidSlab {
    /// Rank `rank`'s slab of the lattice whose complete state is `global` (every rank builds
    /// the same one), as `partition` cuts it.
    pub fn new(
        global: &LatticeSnapshot<f64>,
        partition: &SlabPartition,
        rank: usize,
    ) -> Result<Self, ParallelError> {
        let periodic = matches!(global.faces[4], FaceBoundary::Periodic);
        if partition.periodic() != periodic
            || partition.owned(partition.ranks() - 1).end != global.dims.nz
        {
            return Err(ParallelError::PartitionMismatch {
                planes: global.dims.nz,
                periodic,
            });
        }
        let d = global.dims;
        let owned = partition.owned(rank);
        let (below, above) = partition.neighbours(rank);
        let h = partition.halo();
        // The exchanged halo planes and, outside them, the seal plane.
        let halo = [below, above].map(|n| if n.is_some() { h + SEAL_PLANES } else { 0 });
        let nz = owned.len() + halo[0] + halo[1];
        let local = Dims { nz, ..d };
        let mut faces = global.faces;
        if below.is_some() {
            faces[4] = FaceBoundary::NoSlip;
        }
        if above.is_some() {
            faces[5] = FaceBoundary::NoSlip;
        }
        // Global plane of each local one.
        let planes: Vec<usize> = (0..nz)
            .map(|k| (owned.start + d.nz + k - halo[0]) % d.nz)
            .collect();
        let plane = d.nx * d.ny;
        let cells = d.cells();
        let mut populations = Vec::with_capacity(Q * plane * nz);
        for i in 0..Q {
            for &z in &planes {
                let a = i * cells + z * plane;
                populations.extend_from_slice(&global.populations[a..a + plane]);
            }
        }
        let mut flags = Vec::with_capacity(plane * nz);
        let mut owners = Vec::with_capacity(plane * nz);
        let (mut exchange_bodies, mut exchange) = (Vec::new(), Vec::new());
        let seal =
            |k: usize| (halo[0] > 0 && k < SEAL_PLANES) || (halo[1] > 0 && k >= nz - SEAL_PLANES);
        for (k, &z) in planes.iter().enumerate() {
            if seal(k) {
                flags.extend(std::iter::repeat_n(1u8, plane));
                owners.extend(std::iter::repeat_n(NO_BODY, plane));
                exchange_bodies.extend(std::iter::repeat_n(Vec::new(), d.ny));
                exchange.extend(std::iter::repeat_n(Vec::new(), d.ny));
                continue;
            }
            flags.extend_from_slice(&global.flags[z * plane..(z + 1) * plane]);
            owners.extend_from_slice(&global.owners[z * plane..(z + 1) * plane]);
            let rows = z * d.ny..(z + 1) * d.ny;
            exchange_bodies.extend_from_slice(&global.exchange_bodies[rows.clone()]);
            exchange.extend_from_slice(&global.exchange[rows]);
        }
        let snap = LatticeSnapshot {
            dims: local,
            q: Q,
            faces,
            collision: global.collision,
            relaxation: global.relaxation,
            body_force_lu: global.body_force_lu,
            steps: global.steps,
            swapped: global.swapped,
            populations,
            flags,
            owners,
            body_motion: global.body_motion.clone(),
            exchange_bodies,
            exchange,
        };
        let mut lattice = LatticeD3Q15::new(&LatticeConfig {
            dims: local,
            faces,
            collision: global.collision,
            tau: 1.0 / global.relaxation.omega_plus,
        })?;
        lattice.restore(&snap)?;
        let periods = Periods([0, 1, 2].map(|a| {
            matches!(global.faces[2 * a], FaceBoundary::Periodic).then_some(d.extent(a) as f64)
        }));
        lattice.set_slab_geometry(&planes, periods)?;
        let n = Q * plane * h;
        Ok(Self {
            lattice,
            global: d,
            owned,
            halo,
            width: h,
            planes,
            fluid_total: global.flags.iter().filter(|&&f| f == 0).count(),
            below,
            above,
            send: Vec::with_capacity(n),
            recv: vec![0.0; n],
            cover: Vec::new(),
            exchange_s: 0.0,
        })
    }

    /// The cut of the lattice `global` into `ranks` slabs balanced by the kernel's work on
    /// each plane ([`plane_work`]), periodic in z where the lattice is.
    pub fn partition(
        global: &LatticeSnapshot<f64>,
        ranks: usize,
    ) -> Result<SlabPartition, ParallelError> {
        Self::partition_with_halo(global, ranks, HALO_PLANES)
    }

    /// [`FluidSlab::partition`] for slabs with `halo` halo planes per shared side (e.g.
    /// [`crate::slabs::MOVING_BODY_HALO_PLANES`] where bodies are re-mapped).
    pub fn partition_with_halo(
        global: &LatticeSnapshot<f64>,
        ranks: usize,
        halo: usize,
    ) -> Result<SlabPartition, ParallelError> {
        let weight = plane_work(global);
        let periodic = matches!(global.faces[4], FaceBoundary::Periodic);
        SlabPartition::balanced_with_halo(&weight, ranks, periodic, halo)
    }

    /// The slab's own lattice, halos included.
    pub fn lattice(&self) -> &LatticeD3Q15 {
        &self.lattice
    }

    /// The slab's own lattice, to set what its snapshot does not carry (the bodies' radii and
    /// surface rule, as on the whole lattice).
    pub fn lattice_mut(&mut self) -> &mut LatticeD3Q15 {
        &mut self.lattice
    }

    /// The z-planes of the whole lattice this rank owns.
    pub fn owned(&self) -> Range<usize> {
        self.owned.clone()
    }

    /// The slab's own planes as indices into its lattice's z range (halos excluded); the
    /// whole lattice's plane of local plane k is `planes()[k]`.
    pub fn owned_planes(&self) -> Range<usize> {
        self.halo[0]..self.halo[0] + self.owned.len()
    }

    /// The whole lattice's dimensions.
    pub fn global_dims(&self) -> Dims {
        self.global
    }

    /// The whole lattice's z-plane of each of the slab's planes, halos included (a halo
    /// across the periodic seam has the plane it copies).
    pub fn planes(&self) -> &[usize] {
        &self.planes
    }

    /// Fluid cells of the whole lattice, as of the last [`FluidSlab::cover_cells`] (what
    /// `Lattice::fluid_cells` of the undivided lattice says).
    pub fn fluid_cells(&self) -> usize {
        self.fluid_total
    }

    /// Wall-clock time this rank spent in halo exchanges so far (s): the copies out and in
    /// and the messages, waiting for a slower neighbour included.
    pub fn exchange_s(&self) -> f64 {
        self.exchange_s
    }

    /// Time steps taken.
    pub fn steps(&self) -> u64 {
        self.lattice.steps()
    }

    /// The slab's own cells (linear indices of its lattice, halos excluded).
    pub fn owned_cells(&self) -> Range<usize> {
        let plane = self.global.nx * self.global.ny;
        let first = self.halo[0] * plane;
        first..first + self.owned.len() * plane
    }

    /// Gathers per-cell values `values` (one per cell of the slab's lattice) of the owned
    /// cells of every rank on `root`, in the whole lattice's cell order; `None` elsewhere.
    /// Collective.
    pub fn gather_cells(
        &self,
        comm: &dyn Comm,
        root: usize,
        values: &[f64],
    ) -> Result<Option<Vec<f64>>, ParallelError> {
        Ok(comm
            .gather(root, &values[self.owned_cells()])?
            .map(|parts| parts.concat()))
    }

    /// Fluid cells of the owned planes.
    pub fn owned_fluid_cells(&self) -> usize {
        let plane = self.global.nx * self.global.ny;
        let first = self.halo[0] * plane;
        self.lattice.flags()[first..first + self.owned.len() * plane]
            .iter()
            .filter(|&&f| f == 0)
            .count()
    }

    /// One fluid step on every rank; after the odd step of a pair the halos are exchanged.
    /// Collective.
    pub fn step(&mut self, comm: &dyn Comm) -> Result<(), ParallelError> {
        self.lattice.step();
        if self.lattice.steps() % 2 == 0 {
            let t = std::time::Instant::now();
            self.exchange_halos(comm)?;
            self.exchange_s += t.elapsed().as_secs_f64();
        }
        Ok(())
    }

    fn exchange_halos(&mut self, comm: &dyn Comm) -> Result<(), ParallelError> {
        let n = self.owned.len();
        let first = self.halo[0];
        // Upwards: the top owned planes to the rank above, the halo below from the rank below.
        self.send.clear();
        if self.above.is_some() {
            self.lattice
                .copy_planes_out(first + n - self.width..first + n, &mut self.send)?;
        }
        comm.shift(self.above, &self.send, self.below, &mut self.recv)?;
        if self.below.is_some() {
            self.lattice.copy_planes_in(SEAL_PLANES, &self.recv)?;
        }
        // Downwards: the bottom owned planes to the rank below, the halo above from above.
        self.send.clear();
        if self.below.is_some() {
            self.lattice
                .copy_planes_out(first..first + self.width, &mut self.send)?;
        }
        comm.shift(self.below, &self.send, self.above, &mut self.recv)?;
        if self.above.is_some() {
            self.lattice.copy_planes_in(first + n, &self.recv)?;
        }
        Ok(())
    }

    /// The stability guard over the whole lattice: the same error, naming the same cell, as
    /// `quicksand_lbm::guard::check` on the undivided lattice. Collective.
    pub fn check_stability(&self, comm: &dyn Comm, mach_limit: f64) -> Result<(), ParallelError> {
        let plane = self.global.nx * self.global.ny;
        let first = self.halo[0] * plane;
        let local = first..first + self.owned.len() * plane;
        let found = first_unstable(&self.lattice, local, mach_limit);
        let mut global_cell = [found.map_or(u64::MAX, |(c, _)| {
            (c - first + self.owned.start * plane) as u64
        })];
        comm.all_min(&mut global_cell)?;
        if global_cell[0] == u64::MAX {
            return Ok(());
        }
        let cell = global_cell[0] as usize;
        let mut owner = [if self.owned.contains(&(cell / plane)) {
            comm.rank() as u64
        } else {
            u64::MAX
        }];
        comm.all_min(&mut owner)?;
        let mut what = match found {
            Some((_, Instability::Density(v))) if owner[0] == comm.rank() as u64 => vec![0.0, v],
            Some((_, Instability::Velocity(v))) if owner[0] == comm.rank() as u64 => vec![1.0, v],
            Some((_, Instability::Mach(v))) if owner[0] == comm.rank() as u64 => vec![2.0, v],
            _ => Vec::new(),
        };
        comm.broadcast(owner[0] as usize, &mut what)?;
        let value = what.get(1).copied().unwrap_or(f64::NAN);
        let instability = match what.first().map(|&k| k as usize) {
            Some(0) => Instability::Density(value),
            Some(1) => Instability::Velocity(value),
            _ => Instability::Mach(value),
        };
        let (x, y, z) = self.global.coords(cell);
        Err(instability
            .error(self.lattice.steps(), [x, y, z], mach_limit)
            .into())
    }

    /// The bodies' mean force and torque per step over the last step pair (lattice units), as
    /// `Lattice::body_loads` of the undivided lattice gives them, on every rank. The ranks own
    /// consecutive rows in rank order, so the loads are summed along the ranks: each rank adds
    /// its owned rows' sums, in row order, to the running loads it receives from the rank
    /// below and passes them on (`Lattice::add_row_exchange`), and the last rank sends the
    /// result to all: the undivided lattice's additions in its order, with 6 values per body
    /// travelling instead of every row's sums (about 1.6 MB per step pair for the default
    /// column on two ranks). Collective.
    pub fn body_loads(&self, comm: &dyn Comm) -> Result<Vec<BodyLoad>, ParallelError> {
        let ny = self.global.ny;
        let first = self.halo[0] * ny;
        let mut mine = Vec::new();
        self.lattice
            .row_exchange(first..first + self.owned.len() * ny, &mut mine);
        let bodies = self.lattice.body_motion().len();
        let mut loads = vec![BodyLoad::default(); bodies];
        let (rank, size) = (comm.rank(), comm.size());
        let flat = |loads: &[BodyLoad]| -> Vec<f64> {
            loads
                .iter()
                .flat_map(|l| l.force_lu.into_iter().chain(l.torque_lu))
                .collect()
        };
        let unflat = |v: &[f64], loads: &mut [BodyLoad]| {
            for (l, c) in loads.iter_mut().zip(v.chunks_exact(6)) {
                l.force_lu = [c[0], c[1], c[2]];
                l.torque_lu = [c[3], c[4], c[5]];
            }
        };
        let mut recv = vec![0.0; 6 * bodies];
        for stage in 0..size {
            if stage == rank {
                LatticeD3Q15::add_row_exchange(&mine, &mut loads);
            }
            if stage + 1 < size {
                let dest = (stage == rank).then_some(rank + 1);
                let source = (stage + 1 == rank).then_some(stage);
                let send = if dest.is_some() {
                    flat(&loads)
                } else {
                    Vec::new()
                };
                comm.shift(dest, &send, source, &mut recv)?;
                if source.is_some() {
                    unflat(&recv, &mut loads);
                }
            }
        }
        let mut all = if rank + 1 == size {
            flat(&loads)
        } else {
            Vec::new()
        };
        comm.broadcast(size - 1, &mut all)?;
        unflat(&all, &mut loads);
        Ok(loads)
    }

    /// `Lattice::cover_cells_with` of the undivided lattice, slab by slab: `cover` is the
    /// body covering each of the slab's cells, halos included (e.g.
    /// `quicksand_coupling::mapping::map_grains_planes` over [`FluidSlab::planes`]); every
    /// rank applies it, the owned cells' covering terms, the moving walls' injected mass per
    /// owned row and the owned fluid cells are gathered in the whole lattice's order, and every
    /// rank sums them as the undivided lattice does. Returns each body's momentum received, on
    /// every rank. Needs [`crate::slabs::MOVING_BODY_HALO_PLANES`] halo planes. Collective.
    pub fn cover_cells(
        &mut self,
        comm: &dyn Comm,
        cover: &[u32],
        mass: CoverMass,
    ) -> Result<Vec<BodyLoad>, ParallelError> {
        let plane = self.global.nx * self.global.ny;
        let first = self.halo[0] * plane;
        let owned = first..first + self.owned.len() * plane;
        // The seal planes stay resting obstacles, whatever reaches into them.
        self.cover.clear();
        self.cover.extend_from_slice(cover);
        let nz = self.planes.len();
        if self.halo[0] > 0 {
            self.cover[..SEAL_PLANES * plane].fill(NO_BODY);
        }
        if self.halo[1] > 0 && self.cover.len() == nz * plane {
            self.cover[(nz - SEAL_PLANES) * plane..].fill(NO_BODY);
        }
        let mut terms = Vec::new();
        self.lattice
            .cover_cells_local(&self.cover, owned.clone(), &mut terms)?;
        let all_terms = self.all_gather(comm, &terms)?;
        let ny = self.global.ny;
        let rows = self.halo[0] * ny..(self.halo[0] + self.owned.len()) * ny;
        let mut injected = Vec::new();
        if self.lattice.steps() > 0 {
            self.lattice.row_injected_mass(rows, &mut injected);
        }
        let injected = self.all_gather(comm, &injected)?;
        let fluid = self.lattice.flags()[owned]
            .iter()
            .filter(|&&f| f == 0)
            .count();
        let fluid = self.all_gather(comm, &[fluid as f64])?;
        let totals = CoverTotals {
            injected_mass: pairwise_sum(&injected),
            fluid_cells: fluid.iter().map(|&n| n as usize).sum(),
        };
        self.fluid_total = totals.fluid_cells;
        Ok(self.lattice.finish_cover(&all_terms, mass, totals))
    }

    /// Every rank's `mine`, concatenated in rank order, on every rank. Collective.
    fn all_gather(&self, comm: &dyn Comm, mine: &[f64]) -> Result<Vec<f64>, ParallelError> {
        let mut all = comm
            .gather(0, mine)?
            .map(|parts| parts.concat())
            .unwrap_or_default();
        comm.broadcast(0, &mut all)?;
        Ok(all)
    }

    /// Gathers the owned planes of every rank on `root`: there the complete state of the
    /// undivided lattice, built from `template` (the whole lattice's snapshot from which the
    /// slabs were made: its geometry, faces and physics) with this step's populations; `None`
    /// on the other ranks. Collective.
    pub fn gather(
        &self,
        comm: &dyn Comm,
        root: usize,
        partition: &SlabPartition,
        template: Option<&LatticeSnapshot<f64>>,
    ) -> Result<Option<LatticeSnapshot<f64>>, ParallelError> {
        let first = self.halo[0];
        let mut mine = Vec::new();
        self.lattice
            .copy_planes_out(first..first + self.owned.len(), &mut mine)?;
        // The geometry that moving bodies change: flags and owners per cell, and each row's
        // momentum slots (count, then body and 7 sums per slot).
        let cells = self.owned_cells();
        let flags: Vec<f64> = self.lattice.flags()[cells.clone()]
            .iter()
            .map(|&f| f64::from(f))
            .collect();
        let owners: Vec<f64> = self.lattice.owners()[cells]
            .iter()
            .map(|&o| f64::from(o))
            .collect();
        let ny = self.global.ny;
        let (bodies, sums) = self
            .lattice
            .exchange_state(first * ny..(first + self.owned.len()) * ny);
        let mut rows = Vec::new();
        for (b, s) in bodies.iter().zip(&sums) {
            rows.push(b.len() as f64);
            rows.push(s.len() as f64);
            rows.extend(b.iter().map(|&v| f64::from(v)));
            rows.extend(s.iter().flatten());
        }
        let parts = comm.gather(root, &mine)?;
        let flags = comm.gather(root, &flags)?;
        let owners = comm.gather(root, &owners)?;
        let rows = comm.gather(root, &rows)?;
        let (Some(parts), Some(flags), Some(owners), Some(rows), Some(template)) =
            (parts, flags, owners, rows, template)
        else {
            return Ok(None);
        };
        let plane = self.global.nx * self.global.ny;
        let cells = self.global.cells();
        let mut populations = vec![0.0; Q * cells];
        for (r, part) in parts.iter().enumerate() {
            let z = partition.owned(r);
            let len = z.len() * plane;
            if part.len() != Q * len {
                return Err(crate::CommError::Length {
                    rank: r,
                    me: comm.rank(),
                    expected: Q * len,
                    got: part.len(),
                }
                .into());
            }
            for i in 0..Q {
                let a = i * cells + z.start * plane;
                populations[a..a + len].copy_from_slice(&part[i * len..(i + 1) * len]);
            }
        }
        let (mut exchange_bodies, mut exchange) = (Vec::new(), Vec::new());
        for part in &rows {
            let mut k = 0;
            while k + 1 < part.len() {
                let (nb, ns) = (part[k] as usize, part[k + 1] as usize);
                k += 2;
                exchange_bodies.push(part[k..k + nb].iter().map(|&v| v as u32).collect());
                k += nb;
                exchange.push(
                    part[k..k + 7 * ns]
                        .chunks_exact(7)
                        .map(|c| std::array::from_fn(|a| c[a]))
                        .collect(),
                );
                k += 7 * ns;
            }
        }
        Ok(Some(LatticeSnapshot {
            // The force of the coming steps, the same on every rank (the base-frame loads of
            // a shaking run change it between steps).
            body_force_lu: self.lattice.body_force(),
            steps: self.lattice.steps(),
            swapped: self.lattice.steps() % 2 == 1,
            populations,
            flags: flags.concat().into_iter().map(|f| f as u8).collect(),
            owners: owners.concat().into_iter().map(|o| o as u32).collect(),
            body_motion: self.lattice.body_motion().to_vec(),
            exchange_bodies,
            exchange,
            ..template.clone()
        }))
    }
}

/// Cost of the kernel's work items relative to a fluid cell on the vector path, in tenths:
/// (fluid cell, link into a moving body, link into a resting obstacle, cell on the general
/// path). Measured on this project's machine (2 cores, AVX-512, one thread, 2026-12-22): a
/// vector cell about 10-13 ns (`bench lbm`, one thread); a body link about 16 ns (the default
/// soil column's fluid steps, 4.3 ms a step for 60,600 fluid cells and 184,000 body links
/// once the cells and the general cells are taken out); a general-path cell about 0.2 us
/// (a 64 x 64 x 66 box with no-slip z faces against the periodic 64^3 one, 52 against 75
/// MLUPS: 1.7 ms a step for its 8,192 face cells). An obstacle link is two scalar copies
/// around the vector path, taken as half a cell (not measured).
const WORK_TENTHS: [usize; 4] = [10, 16, 5, 150];

/// The kernel's work on each z-plane of the lattice `global`, in tenths of a vector-path
/// fluid cell ([`WORK_TENTHS`]): its fluid cells, their links into moving bodies and into
/// resting obstacles, and the fluid cells with a link through a non-periodic face (the
/// general path). In a soil deposit at 6 cells per grain diameter the body links are three
/// per fluid cell and outweigh the cells: a cut balanced by fluid cells alone gave the
/// default column's lower rank, which holds most of the deposit, 63 % of the work.
pub fn plane_work(global: &LatticeSnapshot<f64>) -> Vec<usize> {
    use quicksand_lbm::{Stencil, D3Q15};
    let d = global.dims;
    let periodic = [0, 1, 2].map(|a| matches!(global.faces[2 * a], FaceBoundary::Periodic));
    let step = |v: usize, e: i32, n: usize, p: bool| -> Option<usize> {
        let w = v as i64 + i64::from(e);
        if (0..n as i64).contains(&w) {
            Some(w as usize)
        } else {
            p.then(|| w.rem_euclid(n as i64) as usize)
        }
    };
    (0..d.nz)
        .map(|z| {
            let mut work = 0;
            for y in 0..d.ny {
                for x in 0..d.nx {
                    if global.flags[d.index(x, y, z)] != 0 {
                        continue;
                    }
                    let (mut body, mut obstacle, mut face) = (0, 0, false);
                    for e in D3Q15::E.iter().skip(1) {
                        let n = (
                            step(x, e[0], d.nx, periodic[0]),
                            step(y, e[1], d.ny, periodic[1]),
                            step(z, e[2], d.nz, periodic[2]),
                        );
                        let (Some(xn), Some(yn), Some(zn)) = n else {
                            face = true;
                            continue;
                        };
                        let c = d.index(xn, yn, zn);
                        if global.flags[c] != 0 {
                            match global.owners[c] {
                                NO_BODY => obstacle += 1,
                                _ => body += 1,
                            }
                        }
                    }
                    work += match face {
                        true => WORK_TENTHS[3],
                        false => WORK_TENTHS[0],
                    } + body * WORK_TENTHS[1]
                        + obstacle * WORK_TENTHS[2];
                }
            }
            work
        })
        .collect()
}
