//! The grain system: state, neighbour list, force kernel and velocity-Verlet integration.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::boundary::Wall;
use crate::contact::{pair_response, ContactLaw, PairLaw, RollingInput};
use crate::material::Material;
use crate::neighbour::{CellGrid, NeighbourList, PeriodicBox};
use crate::particles::{Motion, ParticleSpec, Particles, PermuteScratch};
use crate::DemError;

mod snapshot;

pub use snapshot::SystemSnapshot;

/// Global settings of a DEM run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemConfig {
    /// Periodic box length along x (m), > 0.
    pub length_x_m: f64,
    /// Periodic box length along y (m), > 0.
    pub length_y_m: f64,
    /// Periodic box length along z (m), > 0, or `None` (default) for an open z (bounded by
    /// walls or gravity). A periodic z needs at least three neighbour cells along it,
    /// `length_z_m >= 3 (2 r_max + skin)`.
    #[serde(default)]
    pub length_z_m: Option<f64>,
    /// Gravitational acceleration (m/s^2), e.g. (0, 0, -9.81).
    pub gravity_m_s2: DVec3,
    /// Time step (s), > 0 and at most `time_step_safety` times the critical step.
    pub time_step_s: f64,
    /// Largest accepted fraction of the critical time step (-), in (0, 1]. Default 0.2: the
    /// critical step is the stability limit 2 sqrt(m*/k) of velocity Verlet for the stiffest
    /// linear contact of the two lightest grains, or the Rayleigh time for Hertz; grains with
    /// several contacts see a stiffer effective spring, and 0.2 of the Rayleigh time is the usual
    /// Hertz-Mindlin practice (EDEM, Yade use 0.2-0.3).
    pub time_step_safety: f64,
    /// Verlet skin (m), > 0: pairs closer than r_i + r_j + skin are listed and the list is
    /// rebuilt once some grain has moved more than skin / 2. A tenth of the mean radius or more
    /// is typical.
    pub skin_m: f64,
    /// Cundall local non-viscous damping coefficient alpha (-), in [0, 1): each force component
    /// is reduced by alpha |F| in the direction of the velocity (Cundall 1987). Default 0 (off);
    /// 0.7 is Cundall's value for quasi-static preparation. It is not physical: switch it off
    /// for dynamics.
    pub local_damping: f64,
}

impl DemConfig {
    /// A config with the documented defaults for the given box, gravity and step.
    pub fn new(length_x_m: f64, length_y_m: f64, time_step_s: f64, skin_m: f64) -> Self {
        Self {
            length_x_m,
            length_y_m,
            length_z_m: None,
            gravity_m_s2: DVec3::new(0.0, 0.0, -9.81),
            time_step_s,
            time_step_safety: 0.2,
            skin_m,
            local_damping: 0.0,
        }
    }
}

/// A contact law for one pair of material ids (order irrelevant).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairContactLaw {
    /// First material id.
    pub material_a: u16,
    /// Second material id.
    pub material_b: u16,
    /// The law.
    pub law: ContactLaw,
}

/// One contact as seen by measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactInfo {
    /// Particle index `i`.
    pub i: usize,
    /// Partner index, `None` for a wall contact.
    pub j: Option<usize>,
    /// Wall index for a wall contact.
    pub wall: Option<usize>,
    /// Unit normal from `i` towards the partner.
    pub normal: DVec3,
    /// Branch vector (m): centre of `i` to centre of `j` (minimum image), or to the contact
    /// point on the wall.
    pub branch_m: DVec3,
    /// Overlap (m), > 0.
    pub overlap_m: f64,
    /// Contact force on `i` (N).
    pub force_on_i_n: DVec3,
    /// Tangential spring displacement (m), the contact history: displacement of the partner's
    /// contact point relative to `i`'s, so the elastic tangential force on `i` is k_t times it.
    pub tangential_spring_m: DVec3,
}

/// Granularity of the wall pass partial sums (fixed, independent of the thread count).
const WALL_BLOCK: usize = 2048;
/// Grains per block of the parallel list build (fixed, independent of the thread count).
const REBUILD_BLOCK: usize = 1024;
/// Below this many grains the kernel runs on the calling thread (same result either way).
const SERIAL_BELOW: usize = 1024;

/// Grains, walls, contact laws and their neighbour list, advanced by velocity Verlet.
#[derive(Debug, Clone)]
pub struct System {
    config: DemConfig,
    bx: PeriodicBox,
    materials: Vec<Material>,
    n_mat: usize,
    laws: Vec<PairLaw>,
    has_rolling: bool,
    particles: Particles,
    walls: Vec<Wall>,
    wall_state: Vec<(DVec3, DVec3)>,
    wall_tangential: Vec<DVec3>,
    wall_rolling: Vec<DVec3>,
    wall_force_n: Vec<DVec3>,
    wall_partial: Vec<DVec3>,
    list: NeighbourList,
    grid: CellGrid,
    critical_step_s: f64,
    critical_criterion: &'static str,
    time_s: f64,
    steps: u64,
    forces_valid: bool,
    scratch: RebuildScratch,
}

#[derive(Debug, Clone, Default)]
struct RebuildScratch {
    keys: Vec<u32>,
    cell_start: Vec<u32>,
    perm: Vec<u32>,
    permute: PermuteScratch,
    old_id: Vec<u32>,
    old_index_of_id: Vec<u32>,
    old_row_start: Vec<u32>,
    old_partner: Vec<u32>,
    old_tangential: Vec<DVec3>,
    old_rolling: Vec<DVec3>,
    block_partners: Vec<Vec<u32>>,
    block_rows: Vec<Vec<u32>>,
    block_cells: Vec<Vec<usize>>,
    wall_tmp: Vec<DVec3>,
}

impl System {
    /// [`System::new`] with one material (id 0) and one contact law between its grains.
    pub fn single_material(
        config: DemConfig,
        material: Material,
        law: ContactLaw,
        particles: &[ParticleSpec],
        walls: Vec<Wall>,
    ) -> Result<Self, DemError> {
        let pair = PairContactLaw {
            material_a: 0,
            material_b: 0,
            law,
        };
        Self::new(config, vec![material], &[pair], particles, walls)
    }

    /// Builds a system; checks every parameter, that each pair of materials that can meet has a
    /// law, and that the time step respects the safety fraction.
    pub fn new(
        config: DemConfig,
        materials: Vec<Material>,
        laws: &[PairContactLaw],
        particles: &[ParticleSpec],
        walls: Vec<Wall>,
    ) -> Result<Self, DemError> {
        for (name, v) in [
            ("length_x_m", config.length_x_m),
            ("length_y_m", config.length_y_m),
            ("time_step_s", config.time_step_s),
            ("skin_m", config.skin_m),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(DemError::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and > 0",
                });
            }
        }
        if let Some(lz) = config.length_z_m {
            if !(lz > 0.0 && lz.is_finite()) {
                return Err(DemError::InvalidParameter {
                    name: "length_z_m",
                    value: lz,
                    reason: "must be finite and > 0",
                });
            }
        }
        if !(config.time_step_safety > 0.0 && config.time_step_safety <= 1.0) {
            return Err(DemError::InvalidParameter {
                name: "time_step_safety",
                value: config.time_step_safety,
                reason: "must lie in (0, 1]",
            });
        }
        if !(config.local_damping >= 0.0 && config.local_damping < 1.0) {
            return Err(DemError::InvalidParameter {
                name: "local_damping",
                value: config.local_damping,
                reason: "must lie in [0, 1)",
            });
        }
        if !config.gravity_m_s2.is_finite() {
            return Err(DemError::NonFinite {
                name: "gravity_m_s2",
                index: 0,
            });
        }
        for m in &materials {
            m.validate()?;
        }
        let n_mat = materials.len();
        let mut table: Vec<Option<PairLaw>> = vec![None; n_mat * n_mat];
        for pl in laws {
            pl.law.validate()?;
            let (a, b) = (pl.material_a as usize, pl.material_b as usize);
            for m in [a, b] {
                if m >= n_mat {
                    return Err(DemError::UnknownMaterial {
                        material: m,
                        count: n_mat,
                    });
                }
            }
            let r = PairLaw::resolve(&pl.law, &materials[a], &materials[b]);
            table[a * n_mat + b] = Some(r);
            table[b * n_mat + a] = Some(r);
        }
        let densities: Vec<f64> = materials.iter().map(|m| m.density_kg_m3).collect();
        let parts = Particles::from_specs(particles, &densities)?;
        let mut walls = walls;
        for w in &mut walls {
            w.validate()?;
            if w.material as usize >= n_mat {
                return Err(DemError::UnknownMaterial {
                    material: w.material as usize,
                    count: n_mat,
                });
            }
        }
        let mut used = vec![false; n_mat];
        for &m in &parts.material {
            used[m as usize] = true;
        }
        for a in 0..n_mat {
            for b in 0..n_mat {
                if used[a] && used[b] && table[a * n_mat + b].is_none() {
                    return Err(DemError::MissingContactLaw { a, b });
                }
            }
            if used[a] {
                for w in &walls {
                    let b = w.material as usize;
                    if table[a * n_mat + b].is_none() {
                        return Err(DemError::MissingContactLaw { a, b });
                    }
                }
            }
        }
        let placeholder = PairLaw::resolve(
            &ContactLaw::linear_elastic(1.0),
            &Material {
                density_kg_m3: 1.0,
                youngs_modulus_pa: 1.0,
                poisson_ratio: 0.0,
            },
            &Material {
                density_kg_m3: 1.0,
                youngs_modulus_pa: 1.0,
                poisson_ratio: 0.0,
            },
        );
        let has_rolling = table.iter().flatten().any(|l| l.rolling.is_some());
        let laws: Vec<PairLaw> = table
            .into_iter()
            .map(|l| l.unwrap_or(placeholder))
            .collect();
        let r_max = parts.radius_m.iter().fold(0.0f64, |a, &b| a.max(b));
        let range = 2.0 * r_max + config.skin_m;
        for (axis, l) in [("x", config.length_x_m), ("y", config.length_y_m)] {
            if l < 2.0 * range {
                return Err(DemError::BoxTooSmall {
                    axis,
                    length_m: l,
                    range_m: range,
                    cells: 2,
                });
            }
        }
        if let Some(lz) = config.length_z_m {
            if lz < 3.0 * range {
                return Err(DemError::BoxTooSmall {
                    axis: "z",
                    length_m: lz,
                    range_m: range,
                    cells: 3,
                });
            }
        }
        let n = parts.len();
        let nw = walls.len();
        let n_blocks = n.div_ceil(WALL_BLOCK).max(1);
        let mut sys = Self {
            bx: PeriodicBox {
                length_x_m: config.length_x_m,
                length_y_m: config.length_y_m,
                length_z_m: config.length_z_m.unwrap_or(f64::INFINITY),
            },
            config,
            materials,
            n_mat,
            laws,
            has_rolling,
            particles: parts,
            wall_state: vec![(DVec3::ZERO, DVec3::ZERO); nw],
            wall_tangential: vec![DVec3::ZERO; n * nw],
            wall_rolling: if has_rolling {
                vec![DVec3::ZERO; n * nw]
            } else {
                Vec::new()
            },
            wall_force_n: vec![DVec3::ZERO; nw],
            wall_partial: vec![DVec3::ZERO; n_blocks * nw],
            walls,
            list: NeighbourList::default(),
            grid: CellGrid::default(),
            critical_step_s: f64::INFINITY,
            critical_criterion: "no free grains",
            time_s: 0.0,
            steps: 0,
            forces_valid: false,
            scratch: RebuildScratch::default(),
        };
        sys.update_critical_step();
        sys.check_time_step(sys.config.time_step_s)?;
        sys.rebuild();
        Ok(sys)
    }

    fn update_critical_step(&mut self) {
        let p = &self.particles;
        let mut best = (f64::INFINITY, "no free grains");
        let mut used = vec![false; self.n_mat];
        let mut m_min = f64::INFINITY;
        for i in 0..p.len() {
            if !matches!(p.motion[i], Motion::Free) {
                continue;
            }
            used[p.material[i] as usize] = true;
            m_min = m_min.min(p.mass_kg[i]);
        }
        let mut k_max = 0.0f64;
        let mut hertz = false;
        for a in 0..self.n_mat {
            if !used[a] {
                continue;
            }
            for b in 0..self.n_mat {
                let l = &self.laws[a * self.n_mat + b];
                k_max = k_max.max(l.linear_stiffness_max());
                hertz |= l.normal.is_hertz();
            }
        }
        if k_max > 0.0 && m_min.is_finite() {
            let dt = 2.0 * (0.5 * m_min / k_max).sqrt();
            if dt < best.0 {
                best = (dt, "linear spring: 2 sqrt(m*/k), m* = m_min / 2");
            }
        }
        if hertz {
            for i in 0..p.len() {
                if matches!(p.motion[i], Motion::Free) {
                    let t = self.materials[p.material[i] as usize].rayleigh_time_s(p.radius_m[i]);
                    if t < best.0 {
                        best = (t, "Rayleigh time of the smallest grain");
                    }
                }
            }
        }
        self.critical_step_s = best.0;
        self.critical_criterion = best.1;
    }

    fn check_time_step(&self, dt: f64) -> Result<(), DemError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(DemError::InvalidParameter {
                name: "time_step_s",
                value: dt,
                reason: "must be finite and > 0",
            });
        }
        let limit = self.config.time_step_safety * self.critical_step_s;
        if dt > limit {
            return Err(DemError::TimeStepTooLarge {
                time_step_s: dt,
                limit_s: limit,
                critical_s: self.critical_step_s,
                safety: self.config.time_step_safety,
                criterion: self.critical_criterion,
            });
        }
        Ok(())
    }

    /// Changes the time step (s), refusing one above the safety fraction.
    pub fn set_time_step(&mut self, dt_s: f64) -> Result<(), DemError> {
        self.check_time_step(dt_s)?;
        self.config.time_step_s = dt_s;
        Ok(())
    }

    /// Sets the local damping coefficient (see [`DemConfig::local_damping`]).
    pub fn set_local_damping(&mut self, alpha: f64) -> Result<(), DemError> {
        if !(0.0..1.0).contains(&alpha) {
            return Err(DemError::InvalidParameter {
                name: "local_damping",
                value: alpha,
                reason: "must lie in [0, 1)",
            });
        }
        self.config.local_damping = alpha;
        Ok(())
    }

    /// Critical time step (s) and the criterion that set it.
    pub fn critical_time_step(&self) -> (f64, &'static str) {
        (self.critical_step_s, self.critical_criterion)
    }

    /// The settings.
    pub fn config(&self) -> &DemConfig {
        &self.config
    }

    /// The periodic box.
    pub fn periodic_box(&self) -> PeriodicBox {
        self.bx
    }

    /// The grains (index order changes at each list rebuild; use `id` for identity).
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// Mutable access to velocities etc. Changing radii, masses or motion kinds here is not
    /// supported; after moving grains call [`System::invalidate`].
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.forces_valid = false;
        &mut self.particles
    }

    /// Forces a list rebuild and force evaluation before the next step.
    pub fn invalidate(&mut self) {
        self.rebuild();
        self.forces_valid = false;
    }

    /// The walls.
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// Force each wall carries (N) at the last force evaluation: minus the sum of the contact
    /// forces it exerts on the grains.
    pub fn wall_forces_n(&self) -> &[DVec3] {
        &self.wall_force_n
    }

    /// The neighbour list.
    pub fn neighbour_list(&self) -> &NeighbourList {
        &self.list
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Sets the simulated time and the step count to zero, e.g. after a preparation phase, so
    /// that the run proper starts at time 0. Walls with a prescribed motion jump to their
    /// position at time 0.
    pub fn reset_clock(&mut self) {
        self.time_s = 0.0;
        self.steps = 0;
        self.forces_valid = false;
    }

    /// Materials.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// Sorts the grains by cell, rebuilds the Verlet list and carries the contact history over
    /// by id.
    fn rebuild(&mut self) {
        // Far more layers than any packing needs (a settled column of n grains spans about
        // n^(1/3) of them); the cap only binds for grains scattered far along an open z.
        fn max_cell_layers(n: usize) -> usize {
            4 * n + 64
        }
        let n = self.particles.len();
        let skin = self.config.skin_m;
        let bx = self.bx;
        for p in &mut self.particles.position_m {
            *p = bx.wrap(*p);
        }
        let p = &self.particles;
        let r_max = p.radius_m.iter().fold(0.0f64, |a, &b| a.max(b));
        let range = 2.0 * r_max + skin;
        let (mut z_min, mut z_max) = (f64::INFINITY, f64::NEG_INFINITY);
        for x in &p.position_m {
            z_min = z_min.min(x.z);
            z_max = z_max.max(x.z);
        }
        if n == 0 {
            z_min = 0.0;
            z_max = 0.0;
        }
        let grid = CellGrid::new(&bx, range, z_min, z_max, max_cell_layers(n));
        let sc = &mut self.scratch;
        sc.keys.clear();
        sc.keys.extend(
            p.position_m
                .iter()
                .map(|&x| grid.key(grid.coords(x)) as u32),
        );
        let nc = grid.count();
        sc.cell_start.clear();
        sc.cell_start.resize(nc + 1, 0);
        for &k in &sc.keys {
            sc.cell_start[k as usize + 1] += 1;
        }
        for c in 0..nc {
            sc.cell_start[c + 1] += sc.cell_start[c];
        }
        sc.perm.clear();
        sc.perm.resize(n, 0);
        {
            let mut fill = sc.cell_start.clone();
            for (i, &k) in sc.keys.iter().enumerate() {
                sc.perm[fill[k as usize] as usize] = i as u32;
                fill[k as usize] += 1;
            }
        }
        // Keep the old list (old index space) for the history carry-over.
        sc.old_id.clear();
        sc.old_id.extend_from_slice(&p.id);
        sc.old_index_of_id.clear();
        sc.old_index_of_id.resize(n, 0);
        for (i, &id) in p.id.iter().enumerate() {
            sc.old_index_of_id[id as usize] = i as u32;
        }
        std::mem::swap(&mut sc.old_row_start, &mut self.list.row_start);
        std::mem::swap(&mut sc.old_partner, &mut self.list.partner);
        std::mem::swap(&mut sc.old_tangential, &mut self.list.tangential_m);
        std::mem::swap(&mut sc.old_rolling, &mut self.list.rolling_n_m);
        let perm = std::mem::take(&mut sc.perm);
        self.particles.permute(&perm, &mut sc.permute);
        let nw = self.walls.len();
        for hist in [&mut self.wall_tangential, &mut self.wall_rolling] {
            if hist.is_empty() {
                continue;
            }
            sc.wall_tmp.clear();
            for &o in &perm {
                let o = o as usize;
                sc.wall_tmp.extend_from_slice(&hist[o * nw..(o + 1) * nw]);
            }
            std::mem::swap(hist, &mut sc.wall_tmp);
        }
        self.scratch.perm = perm;
        for k in self.scratch.keys.iter_mut() {
            *k = 0;
        }
        let p = &self.particles;
        let sc = &mut self.scratch;
        let list = &mut self.list;
        // Rows are built in parallel in fixed blocks of grains (each block serially, so the
        // list does not depend on the thread count), then concatenated.
        let nb = n.div_ceil(REBUILD_BLOCK).max(1);
        sc.block_partners.resize_with(nb, Vec::new);
        sc.block_rows.resize_with(nb, Vec::new);
        sc.block_cells.resize_with(nb, Vec::new);
        let cell_start = &sc.cell_start;
        let layer_cells = grid.nx * grid.ny;
        let build_block =
            |b: usize, parts: &mut Vec<u32>, rows: &mut Vec<u32>, cells: &mut Vec<usize>| {
                parts.clear();
                rows.clear();
                let mut last_cell = None;
                for i in b * REBUILD_BLOCK..((b + 1) * REBUILD_BLOCK).min(n) {
                    let xi = p.position_m[i];
                    let ri = p.radius_m[i];
                    let free_i = matches!(p.motion[i], Motion::Free);
                    let ci = grid.coords(xi);
                    if Some(ci) != last_cell {
                        grid.neighbours(ci, cells);
                        last_cell = Some(ci);
                    }
                    let row0 = parts.len();
                    for &c in cells.iter() {
                        let (a, b) = (cell_start[c] as usize, cell_start[c + 1] as usize);
                        // Pairs across a periodic z boundary go into the top-layer grain's row
                        // (module doc of `neighbour`); nz >= 3 keeps the two cases apart.
                        let cz = c / layer_cells;
                        let first = if grid.periodic_z && ci.2 == 0 && cz == grid.nz - 1 {
                            continue;
                        } else if grid.periodic_z && ci.2 == grid.nz - 1 && cz == 0 {
                            a
                        } else {
                            a.max(i + 1)
                        };
                        for j in first..b {
                            if !free_i && !matches!(p.motion[j], Motion::Free) {
                                continue;
                            }
                            let d = bx.separation(xi, p.position_m[j]);
                            let r = ri + p.radius_m[j] + skin;
                            if d.length_squared() < r * r {
                                parts.push(j as u32);
                            }
                        }
                    }
                    parts[row0..].sort_unstable();
                    rows.push((parts.len() - row0) as u32);
                }
            };
        if n >= SERIAL_BELOW {
            sc.block_partners
                .par_iter_mut()
                .zip(sc.block_rows.par_iter_mut())
                .zip(sc.block_cells.par_iter_mut())
                .enumerate()
                .for_each(|(b, ((parts, rows), cells))| build_block(b, parts, rows, cells));
        } else {
            for (b, ((parts, rows), cells)) in sc
                .block_partners
                .iter_mut()
                .zip(sc.block_rows.iter_mut())
                .zip(sc.block_cells.iter_mut())
                .enumerate()
            {
                build_block(b, parts, rows, cells);
            }
        }
        list.row_start.clear();
        list.partner.clear();
        list.row_start.push(0);
        for (parts, rows) in sc.block_partners.iter().zip(&sc.block_rows) {
            list.partner.extend_from_slice(parts);
            for &len in rows {
                let last = *list.row_start.last().unwrap_or(&0);
                list.row_start.push(last + len);
            }
        }
        // History carry-over by id.
        let m = list.partner.len();
        list.tangential_m.clear();
        list.tangential_m.resize(m, DVec3::ZERO);
        list.rolling_n_m.clear();
        if self.has_rolling {
            list.rolling_n_m.resize(m, DVec3::ZERO);
        }
        if !sc.old_row_start.is_empty() {
            let find = |a: u32, b: u32| -> Option<usize> {
                let oi = sc.old_index_of_id[a as usize] as usize;
                let (s, e) = (
                    sc.old_row_start[oi] as usize,
                    sc.old_row_start[oi + 1] as usize,
                );
                (s..e).find(|&k| sc.old_id[sc.old_partner[k] as usize] == b)
            };
            for i in 0..n {
                let a = p.id[i];
                for e in list.row_start[i] as usize..list.row_start[i + 1] as usize {
                    let b = p.id[list.partner[e] as usize];
                    let (k, sign) = match find(a, b) {
                        Some(k) => (k, 1.0),
                        None => match find(b, a) {
                            Some(k) => (k, -1.0),
                            None => continue,
                        },
                    };
                    list.tangential_m[e] = sc.old_tangential[k] * sign;
                    if self.has_rolling && !sc.old_rolling.is_empty() {
                        list.rolling_n_m[e] = sc.old_rolling[k] * sign;
                    }
                }
            }
        }
        // Chunks: groups of whole cell layers, at least `min_chunk` grains each.
        list.chunk_start.clear();
        list.chunk_start.push(0);
        let min_chunk = (n / 64).max(64);
        let layer_size = grid.nx * grid.ny;
        let mut last = 0usize;
        for z in 1..grid.nz {
            let s = sc.cell_start[z * layer_size] as usize;
            if s - last >= min_chunk {
                list.chunk_start.push(s);
                last = s;
            }
        }
        if n > last || list.chunk_start.len() == 1 {
            list.chunk_start.push(n);
        }
        // With a periodic z the last chunk also writes chunk 0, which the two-phase scheme
        // keeps free of conflicts only for an even number of chunks (or a single one): merge
        // the last two chunks of an odd count.
        let n_chunks = list.chunk_start.len() - 1;
        if grid.periodic_z && n_chunks >= 3 && n_chunks % 2 == 1 {
            list.chunk_start.remove(n_chunks - 1);
        }
        list.reference_position_m.clear();
        list.reference_position_m.extend_from_slice(&p.position_m);
        list.builds += 1;
        self.grid = grid;
        self.forces_valid = false;
    }

    /// One fused pass over fixed blocks of grains (block size independent of the thread count):
    /// `half_kicks` half kicks with the stored forces (0, 1 or 2), a drift by `drift_dt` (0 for
    /// none), then forces and torques reset to the wall contacts at time `self.time_s` (history
    /// advanced by `hist_dt`). Returns the largest squared displacement since the last build.
    fn block_pass(&mut self, half_kicks: u32, drift_dt: f64, hist_dt: f64) -> f64 {
        let n = self.particles.len();
        let t = self.time_s;
        for (w, st) in self.walls.iter().zip(self.wall_state.iter_mut()) {
            let (u, v) = w.motion.state(t);
            *st = (w.point_m + u, v);
        }
        let nw = self.walls.len();
        let p = &mut self.particles;
        let ctx = BlockCtx {
            half_dt: 0.5 * self.config.time_step_s,
            half_kicks,
            drift_dt,
            hist_dt,
            gravity: self.config.gravity_m_s2,
            alpha: self.config.local_damping,
            walls: &self.walls,
            state: &self.wall_state,
            radius: &p.radius_m,
            mass: &p.mass_kg,
            inv_mass: &p.inv_mass_per_kg,
            inv_inertia: &p.inv_inertia,
            external_force: &p.external_force_n,
            external_torque: &p.external_torque_n_m,
            material: &p.material,
            reference: &self.list.reference_position_m,
            laws: &self.laws,
            n_mat: self.n_mat,
        };
        let wt_len = if nw == 0 { WALL_BLOCK } else { WALL_BLOCK * nw };
        let mut empty_t: [DVec3; 0] = [];
        let mut empty_p: [DVec3; 0] = [];
        let (wt, wp): (&mut [DVec3], &mut [DVec3]) = if nw == 0 {
            (&mut empty_t, &mut empty_p)
        } else {
            (&mut self.wall_tangential, &mut self.wall_partial)
        };
        let body = |b: usize,
                    x: &mut [DVec3],
                    v: &mut [DVec3],
                    w: &mut [DVec3],
                    f: &mut [DVec3],
                    tq: &mut [DVec3],
                    ht: &mut [DVec3],
                    hr: Option<&mut [DVec3]>,
                    part: &mut [DVec3]| {
            block_body(&ctx, b * WALL_BLOCK, x, v, w, f, tq, ht, hr, part)
        };
        let max_d2 = if n >= SERIAL_BELOW {
            let it = p
                .position_m
                .par_chunks_mut(WALL_BLOCK)
                .zip(p.velocity_m_s.par_chunks_mut(WALL_BLOCK))
                .zip(p.angular_velocity_rad_s.par_chunks_mut(WALL_BLOCK))
                .zip(p.force_n.par_chunks_mut(WALL_BLOCK))
                .zip(p.torque_n_m.par_chunks_mut(WALL_BLOCK))
                .enumerate();
            if nw == 0 {
                it.map(|(b, ((((x, v), w), f), tq))| {
                    body(b, x, v, w, f, tq, &mut [], None, &mut [])
                })
                .reduce(|| 0.0, f64::max)
            } else if self.has_rolling {
                it.zip(wt.par_chunks_mut(wt_len))
                    .zip(self.wall_rolling.par_chunks_mut(wt_len))
                    .zip(wp.par_chunks_mut(nw))
                    .map(|((((b, ((((x, v), w), f), tq)), ht), hr), part)| {
                        body(b, x, v, w, f, tq, ht, Some(hr), part)
                    })
                    .reduce(|| 0.0, f64::max)
            } else {
                it.zip(wt.par_chunks_mut(wt_len))
                    .zip(wp.par_chunks_mut(nw))
                    .map(|(((b, ((((x, v), w), f), tq)), ht), part)| {
                        body(b, x, v, w, f, tq, ht, None, part)
                    })
                    .reduce(|| 0.0, f64::max)
            }
        } else {
            let hr = if self.has_rolling && nw > 0 {
                Some(&mut self.wall_rolling[..])
            } else {
                None
            };
            body(
                0,
                &mut p.position_m,
                &mut p.velocity_m_s,
                &mut p.angular_velocity_rad_s,
                &mut p.force_n,
                &mut p.torque_n_m,
                wt,
                hr,
                if nw == 0 { &mut [] } else { &mut wp[..nw] },
            )
        };
        if nw > 0 {
            let blocks = if n >= SERIAL_BELOW {
                n.div_ceil(WALL_BLOCK)
            } else {
                1
            };
            for (w, total) in self.wall_force_n.iter_mut().enumerate() {
                *total = DVec3::ZERO;
                for b in 0..blocks {
                    *total += self.wall_partial[b * nw + w];
                }
            }
        }
        max_d2
    }

    /// Adds the grain-pair contact forces (history advanced by `dt`) to the wall forces left by
    /// [`System::block_pass`].
    fn pair_forces(&mut self, dt: f64) {
        let n = self.particles.len();
        let p = &mut self.particles;
        let (force, torque) = (&mut p.force_n, &mut p.torque_n_m);
        let ctx = KernelCtx {
            bx: self.bx,
            dt,
            position: &p.position_m,
            velocity: &p.velocity_m_s,
            omega: &p.angular_velocity_rad_s,
            radius: &p.radius_m,
            inv_mass: &p.inv_mass_per_kg,
            material: &p.material,
            row_start: &self.list.row_start,
            partner: &self.list.partner,
            chunk_start: &self.list.chunk_start,
            laws: &self.laws,
            n_mat: self.n_mat,
            rolling: self.has_rolling,
            parallel: n >= SERIAL_BELOW,
        };
        let n_chunks = ctx.chunk_start.len() - 1;
        let wrap = self.bx.periodic_z() && n_chunks >= 2;
        for parity in 0..2 {
            if parity >= n_chunks {
                break;
            }
            let p0 = ctx.cs(parity);
            let h0 = ctx.row_start[p0] as usize;
            let hr: &mut [DVec3] = if self.has_rolling {
                &mut self.list.rolling_n_m[h0..]
            } else {
                &mut []
            };
            // In the odd phase chunk 0 is idle and the last chunk (odd, the count being even)
            // gets its forces for the pairs across the z boundary.
            let (f_lo, f_hi) = force.split_at_mut(p0);
            let (t_lo, t_hi) = torque.split_at_mut(p0);
            let (wrap_force, wrap_torque): (&mut [DVec3], &mut [DVec3]) = if wrap && parity == 1 {
                (f_lo, t_lo)
            } else {
                (&mut [], &mut [])
            };
            let slices = MutSlices {
                force: f_hi,
                torque: t_hi,
                base: p0,
                tangential: &mut self.list.tangential_m[h0..],
                rolling: hr,
                hbase: h0,
                wrap_force,
                wrap_torque,
            };
            let n_tasks = (n_chunks - parity).div_ceil(2);
            run_tasks(&ctx, parity, n_tasks, slices);
        }
        self.forces_valid = true;
    }

    /// Runs `n` velocity-Verlet steps: per step a half kick, drift, list rebuild when some grain
    /// moved more than half the skin, forces at the new positions, half kick. The closing half
    /// kick of one step and the opening one of the next are applied in the same pass over the
    /// grains (the same arithmetic as two passes). Rotation integrates the angular velocity
    /// (spheres need no orientation). Parallel inside the caller's rayon pool; the result does
    /// not depend on the number of threads.
    pub fn run(&mut self, n: usize) {
        if n == 0 {
            return;
        }
        self.ensure_forces();
        let dt = self.config.time_step_s;
        let half_skin2 = (0.5 * self.config.skin_m).powi(2);
        for k in 0..n {
            self.time_s += dt;
            self.steps += 1;
            let max_d2 = self.block_pass(if k == 0 { 1 } else { 2 }, dt, dt);
            if max_d2 > half_skin2 {
                // Rebuild carries forces and wall history over by permutation.
                self.rebuild();
            }
            self.pair_forces(dt);
        }
        self.kick_only();
    }

    /// Advances one step (see [`System::run`]).
    pub fn step(&mut self) {
        self.run(1);
    }

    /// The closing half kick.
    fn kick_only(&mut self) {
        let g = self.config.gravity_m_s2;
        let alpha = self.config.local_damping;
        let h = 0.5 * self.config.time_step_s;
        let p = &mut self.particles;
        let (f, t, im, ii, m) = (
            &p.force_n,
            &p.torque_n_m,
            &p.inv_mass_per_kg,
            &p.inv_inertia,
            &p.mass_kg,
        );
        let (fe, te) = (&p.external_force_n, &p.external_torque_n_m);
        for i in 0..p.velocity_m_s.len() {
            if im[i] == 0.0 {
                continue;
            }
            half_kick(
                &mut p.velocity_m_s[i],
                &mut p.angular_velocity_rad_s[i],
                f[i] + g * m[i] + fe[i],
                t[i] + te[i],
                im[i],
                ii[i],
                alpha,
                h,
            );
        }
    }

    /// Makes sure forces correspond to the current state (after construction or edits).
    pub fn ensure_forces(&mut self) {
        if !self.forces_valid {
            self.block_pass(0, 0.0, 0.0);
            self.pair_forces(0.0);
        }
    }

    /// Calls `f` for every touching contact (grain pairs and grain-wall), with the force of the
    /// current state evaluated without changing the history.
    pub fn for_each_contact(&self, mut f: impl FnMut(ContactInfo)) {
        let p = &self.particles;
        let n_mat = self.n_mat;
        for i in 0..p.len() {
            let xi = p.position_m[i];
            let ri = p.radius_m[i];
            for e in self.list.row(i) {
                let j = self.list.partner[e] as usize;
                let d = self.bx.separation(xi, p.position_m[j]);
                let rs = ri + p.radius_m[j];
                let dist = d.length();
                if dist >= rs {
                    continue;
                }
                let nrm = d / dist;
                let law = &self.laws[p.material[i] as usize * n_mat + p.material[j] as usize];
                let mut ht = self.list.tangential_m[e];
                let out = pair_response(
                    law,
                    0.0,
                    nrm,
                    rs - dist,
                    ri * p.radius_m[j] / rs,
                    1.0 / (p.inv_mass_per_kg[i] + p.inv_mass_per_kg[j]),
                    p.velocity_m_s[j]
                        - p.velocity_m_s[i]
                        - (ri * p.angular_velocity_rad_s[i]
                            + p.radius_m[j] * p.angular_velocity_rad_s[j])
                            .cross(nrm),
                    &mut ht,
                    None,
                );
                f(ContactInfo {
                    i,
                    j: Some(j),
                    wall: None,
                    normal: nrm,
                    branch_m: d,
                    overlap_m: rs - dist,
                    force_on_i_n: out.force_i,
                    tangential_spring_m: ht,
                });
            }
        }
        for (w_idx, w) in self.walls.iter().enumerate() {
            let (u, vw) = w.motion.state(self.time_s);
            let pt = w.point_m + u;
            for i in 0..p.len() {
                if !matches!(p.motion[i], Motion::Free) {
                    continue;
                }
                let ri = p.radius_m[i];
                let h = (p.position_m[i] - pt).dot(w.normal);
                if h >= ri {
                    continue;
                }
                let nrm = -w.normal;
                let law = &self.laws[p.material[i] as usize * n_mat + w.material as usize];
                let mut ht = self.wall_tangential[i * self.walls.len() + w_idx];
                let out = pair_response(
                    law,
                    0.0,
                    nrm,
                    ri - h,
                    ri,
                    p.mass_kg[i],
                    vw - p.velocity_m_s[i] - (ri * p.angular_velocity_rad_s[i]).cross(nrm),
                    &mut ht,
                    None,
                );
                f(ContactInfo {
                    i,
                    j: None,
                    wall: Some(w_idx),
                    normal: nrm,
                    branch_m: nrm * h,
                    overlap_m: ri - h,
                    force_on_i_n: out.force_i,
                    tangential_spring_m: ht,
                });
            }
        }
    }

    /// Elastic energy stored in the normal and tangential springs (J): (1/2) k_n delta^2 or
    /// (8/15) E* sqrt(R*) delta^(5/2) per contact, plus (1/2) k_t |xi|^2 of the tangential
    /// spring displacement xi (exact for the linear spring, the current-stiffness estimate for
    /// Mindlin).
    pub fn elastic_energy_j(&self) -> f64 {
        let p = &self.particles;
        let mut e = 0.0;
        self.for_each_contact(|c| {
            let mi = p.material[c.i] as usize;
            let (mj, r_star) = match (c.j, c.wall) {
                (Some(j), _) => (
                    p.material[j] as usize,
                    p.radius_m[c.i] * p.radius_m[j] / (p.radius_m[c.i] + p.radius_m[j]),
                ),
                (None, Some(w)) => (self.walls[w].material as usize, p.radius_m[c.i]),
                _ => return,
            };
            let law = &self.laws[mi * self.n_mat + mj];
            let d = c.overlap_m;
            let (en, k_tan) = law.normal.energy(d, r_star);
            let kt = law.tangential.stiffness(k_tan);
            e += en + 0.5 * kt * c.tangential_spring_m.length_squared();
        });
        e
    }
}

trait SignumOrZero {
    fn signum_or_zero(self) -> Self;
}

impl SignumOrZero for DVec3 {
    #[inline(always)]
    fn signum_or_zero(self) -> Self {
        let s = |x: f64| {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        };
        DVec3::new(s(self.x), s(self.y), s(self.z))
    }
}

struct KernelCtx<'a> {
    bx: PeriodicBox,
    dt: f64,
    position: &'a [DVec3],
    velocity: &'a [DVec3],
    omega: &'a [DVec3],
    radius: &'a [f64],
    inv_mass: &'a [f64],
    material: &'a [u16],
    row_start: &'a [u32],
    partner: &'a [u32],
    chunk_start: &'a [usize],
    laws: &'a [PairLaw],
    n_mat: usize,
    rolling: bool,
    parallel: bool,
}

impl KernelCtx<'_> {
    /// Start of chunk `k`, or n beyond the last chunk.
    #[inline]
    fn cs(&self, k: usize) -> usize {
        self.chunk_start[k.min(self.chunk_start.len() - 1)]
    }
}

/// The disjoint mutable state of a range of chunks: forces and torques of grains `base..`,
/// history of entries `hbase..`, and, for the range that holds the last chunk of a periodic-z
/// list in the odd phase, the forces and torques of chunk 0 (`wrap_*`, indexed from grain 0),
/// which the top layer's cross-boundary pairs write.
struct MutSlices<'a> {
    force: &'a mut [DVec3],
    torque: &'a mut [DVec3],
    base: usize,
    tangential: &'a mut [DVec3],
    rolling: &'a mut [DVec3],
    hbase: usize,
    wrap_force: &'a mut [DVec3],
    wrap_torque: &'a mut [DVec3],
}

impl<'a> MutSlices<'a> {
    /// Splits at grain `p` and entry `h`; the wrap slices go with the upper part.
    fn split(self, p: usize, h: usize) -> (MutSlices<'a>, MutSlices<'a>) {
        let (f0, f1) = self.force.split_at_mut(p - self.base);
        let (t0, t1) = self.torque.split_at_mut(p - self.base);
        let (h0, h1) = self.tangential.split_at_mut(h - self.hbase);
        let (r0, r1) = if self.rolling.is_empty() {
            (&mut [][..], &mut [][..])
        } else {
            self.rolling.split_at_mut(h - self.hbase)
        };
        (
            MutSlices {
                force: f0,
                torque: t0,
                base: self.base,
                tangential: h0,
                rolling: r0,
                hbase: self.hbase,
                wrap_force: &mut [],
                wrap_torque: &mut [],
            },
            MutSlices {
                force: f1,
                torque: t1,
                base: p,
                tangential: h1,
                rolling: r1,
                hbase: h,
                wrap_force: self.wrap_force,
                wrap_torque: self.wrap_torque,
            },
        )
    }
}

/// Processes `n_tasks` chunks `k0, k0 + 2, ...`; chunk `k` writes forces of chunks `k` and
/// `k + 1` only (the last chunk of a periodic-z list also chunk 0, their count then being even),
/// so tasks of one parity are independent and each chunk is processed serially in a fixed
/// order: the result is bitwise independent of the thread count.
fn run_tasks(ctx: &KernelCtx, k0: usize, n_tasks: usize, s: MutSlices) {
    if n_tasks == 0 {
        return;
    }
    if n_tasks == 1 {
        // Only the task of the last chunk of a periodic-z list in the odd phase holds wrap
        // slices; every other chunk runs the kernel without the partner-below-base test.
        if s.wrap_force.is_empty() {
            process_chunk::<false>(ctx, k0, s);
        } else {
            process_chunk::<true>(ctx, k0, s);
        }
        return;
    }
    let half = n_tasks / 2;
    let km = k0 + 2 * half;
    let p = ctx.cs(km);
    let h = ctx.row_start[p] as usize;
    let (l, r) = s.split(p, h);
    if ctx.parallel {
        rayon::join(
            || run_tasks(ctx, k0, half, l),
            || run_tasks(ctx, km, n_tasks - half, r),
        );
    } else {
        run_tasks(ctx, k0, half, l);
        run_tasks(ctx, km, n_tasks - half, r);
    }
}

/// Contact forces of the rows of chunk `k`. `WRAP`: partners below the slice base are grains
/// of chunk 0 reached across the periodic z boundary, written through the wrap slices.
fn process_chunk<const WRAP: bool>(ctx: &KernelCtx, k: usize, s: MutSlices) {
    let (start, end) = (ctx.cs(k), ctx.cs(k + 1));
    let base = s.base;
    let hbase = s.hbase;
    let (force, torque, tang, roll) = (s.force, s.torque, s.tangential, s.rolling);
    let (wrap_force, wrap_torque) = (s.wrap_force, s.wrap_torque);
    for i in start..end {
        let xi = ctx.position[i];
        let vi = ctx.velocity[i];
        let wi = ctx.omega[i];
        let ri = ctx.radius[i];
        let imi = ctx.inv_mass[i];
        let mrow = ctx.material[i] as usize * ctx.n_mat;
        let mut fi = DVec3::ZERO;
        let mut ti = DVec3::ZERO;
        let (e0, e1) = (ctx.row_start[i] as usize, ctx.row_start[i + 1] as usize);
        for e in e0..e1 {
            let j = ctx.partner[e] as usize;
            let d = ctx.bx.separation(xi, ctx.position[j]);
            let rj = ctx.radius[j];
            let rs = ri + rj;
            let r2 = d.length_squared();
            let he = e - hbase;
            if r2 >= rs * rs {
                if tang[he] != DVec3::ZERO {
                    tang[he] = DVec3::ZERO;
                }
                if ctx.rolling && roll[he] != DVec3::ZERO {
                    roll[he] = DVec3::ZERO;
                }
                continue;
            }
            let dist = r2.sqrt();
            let nrm = d * (1.0 / dist);
            let overlap = rs - dist;
            let law = &ctx.laws[mrow + ctx.material[j] as usize];
            let r_star = ri * rj / rs;
            let imj = ctx.inv_mass[j];
            let m_star = 1.0 / (imi + imj);
            let wj = ctx.omega[j];
            let v_rel = ctx.velocity[j] - vi - (ri * wi + rj * wj).cross(nrm);
            let rolling = if law.rolling.is_some() {
                Some(RollingInput {
                    w_rel: wi - wj,
                    inv_ir: imi / (1.4 * ri * ri) + imj / (1.4 * rj * rj),
                    moment_n_m: &mut roll[he],
                })
            } else {
                None
            };
            let out = pair_response(
                law,
                ctx.dt,
                nrm,
                overlap,
                r_star,
                m_star,
                v_rel,
                &mut tang[he],
                rolling,
            );
            let tn = nrm.cross(out.tangential_i);
            let mut ti_c = ri * tn;
            let mut tj_c = rj * tn;
            if let Some(m) = out.rolling_moment_i {
                ti_c += m;
                tj_c -= m;
            }
            fi += out.force_i;
            ti += ti_c;
            if WRAP && j < base {
                wrap_force[j] -= out.force_i;
                wrap_torque[j] += tj_c;
            } else {
                force[j - base] -= out.force_i;
                torque[j - base] += tj_c;
            }
        }
        force[i - base] += fi;
        torque[i - base] += ti;
    }
}

/// One half kick of a free grain: v += (F + m g) dt/2 / m, w += T dt/2 / I, with Cundall local
/// damping F_c -= alpha |F_c| sign(v_c) per component when `alpha > 0`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn half_kick(
    v: &mut DVec3,
    w: &mut DVec3,
    mut f: DVec3,
    mut t: DVec3,
    inv_m: f64,
    inv_i: f64,
    alpha: f64,
    half_dt: f64,
) {
    if alpha > 0.0 {
        f -= alpha * f.abs() * v.signum_or_zero();
        t -= alpha * t.abs() * w.signum_or_zero();
    }
    *v += f * (inv_m * half_dt);
    *w += t * (inv_i * half_dt);
}

struct BlockCtx<'a> {
    half_dt: f64,
    half_kicks: u32,
    drift_dt: f64,
    hist_dt: f64,
    gravity: DVec3,
    alpha: f64,
    walls: &'a [Wall],
    state: &'a [(DVec3, DVec3)],
    radius: &'a [f64],
    mass: &'a [f64],
    inv_mass: &'a [f64],
    inv_inertia: &'a [f64],
    external_force: &'a [DVec3],
    external_torque: &'a [DVec3],
    material: &'a [u16],
    reference: &'a [DVec3],
    laws: &'a [PairLaw],
    n_mat: usize,
}

#[allow(clippy::too_many_arguments)]
fn block_body(
    ctx: &BlockCtx,
    start: usize,
    x: &mut [DVec3],
    v: &mut [DVec3],
    w: &mut [DVec3],
    force: &mut [DVec3],
    torque: &mut [DVec3],
    tang: &mut [DVec3],
    mut roll: Option<&mut [DVec3]>,
    partial: &mut [DVec3],
) -> f64 {
    let nw = ctx.walls.len();
    for p in partial.iter_mut() {
        *p = DVec3::ZERO;
    }
    let mut max_d2 = 0.0f64;
    for k in 0..x.len() {
        let i = start + k;
        let im = ctx.inv_mass[i];
        if im != 0.0 {
            let fg = force[k] + ctx.gravity * ctx.mass[i] + ctx.external_force[i];
            let tg = torque[k] + ctx.external_torque[i];
            for _ in 0..ctx.half_kicks {
                half_kick(
                    &mut v[k],
                    &mut w[k],
                    fg,
                    tg,
                    im,
                    ctx.inv_inertia[i],
                    ctx.alpha,
                    ctx.half_dt,
                );
            }
        }
        // Fixed grains have zero velocity, so one update serves every motion kind.
        if ctx.drift_dt != 0.0 {
            x[k] += v[k] * ctx.drift_dt;
        }
        max_d2 = max_d2.max((x[k] - ctx.reference[i]).length_squared());
        let mut fi = DVec3::ZERO;
        let mut ti = DVec3::ZERO;
        if nw > 0 && im != 0.0 {
            let xi = x[k];
            let ri = ctx.radius[i];
            for (wi, wall) in ctx.walls.iter().enumerate() {
                let (pt, vw) = ctx.state[wi];
                let h = (xi - pt).dot(wall.normal);
                let he = k * nw + wi;
                if h >= ri {
                    if tang[he] != DVec3::ZERO {
                        tang[he] = DVec3::ZERO;
                    }
                    if let Some(r) = roll.as_deref_mut() {
                        r[he] = DVec3::ZERO;
                    }
                    continue;
                }
                let nrm = -wall.normal;
                let law = &ctx.laws[ctx.material[i] as usize * ctx.n_mat + wall.material as usize];
                let wk = w[k];
                let v_rel = vw - v[k] - (ri * wk).cross(nrm);
                let rolling = match (&law.rolling, roll.as_deref_mut()) {
                    (Some(_), Some(r)) => Some(RollingInput {
                        w_rel: wk,
                        inv_ir: 1.0 / (1.4 * ctx.mass[i] * ri * ri),
                        moment_n_m: &mut r[he],
                    }),
                    _ => None,
                };
                let out = pair_response(
                    law,
                    ctx.hist_dt,
                    nrm,
                    ri - h,
                    ri,
                    ctx.mass[i],
                    v_rel,
                    &mut tang[he],
                    rolling,
                );
                let mut t = ri * nrm.cross(out.tangential_i);
                if let Some(m) = out.rolling_moment_i {
                    t += m;
                }
                fi += out.force_i;
                ti += t;
                partial[wi] -= out.force_i;
            }
        }
        force[k] = fi;
        torque[k] = ti;
    }
    max_d2
}
