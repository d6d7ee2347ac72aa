//! The lattice's part of the layer measurements, plane by plane: each z-plane's pore-pressure
//! sum and the bounce-back links into bodies its fluid nodes have, computed on the whole
//! lattice or on one rank's slab of it, and combined in the whole lattice's plane order
//! ([`LatticeLayers::combine`]). The combination does the same floating-point operations in
//! the same order wherever the planes were computed, so the layer values of a decomposed run
//! are those of the undivided lattice bit for bit (issue 23, docs/parallel.md).

use quicksand_coupling::Grid;
use quicksand_lbm::{LatticeD3Q15, Stencil, D3Q15};
use rayon::prelude::*;

use super::Layers;

/// One z-plane's share of the layer measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneSums {
    /// The layer the plane's node height lies in (`None`: outside every layer; its pressure
    /// is then not summed).
    pub layer: Option<usize>,
    /// Sum over the plane's fluid cells of the lattice pressure relative to the reference
    /// density (Pa).
    pub pressure_sum_pa: f64,
    /// Fluid cells of the plane.
    pub fluid_cells: usize,
    /// The plane's bounce-back links with a vertical component into bodies, as (body, lattice
    /// direction), in the order one thread meets them (y, then x, then direction).
    pub links: Vec<(u32, u8)>,
}

impl PlaneSums {
    /// Appends the plane to `out` as plain numbers (every value an integer below 2^53 or a
    /// float, so it round-trips exactly), for the ranks' gather.
    pub fn encode(&self, out: &mut Vec<f64>) {
        out.push(self.layer.map_or(-1.0, |k| k as f64));
        out.push(self.pressure_sum_pa);
        out.push(self.fluid_cells as f64);
        out.push(self.links.len() as f64);
        for &(o, i) in &self.links {
            out.push(f64::from(o));
            out.push(f64::from(i));
        }
    }

    /// The planes [`PlaneSums::encode`] wrote one after another into `data`, or `None` where
    /// `data` is not such a sequence.
    pub fn decode_all(data: &[f64]) -> Option<Vec<Self>> {
        let mut planes = Vec::new();
        let mut rest = data;
        while !rest.is_empty() {
            let [layer, pressure, cells, n] = *rest.get(..4)? else {
                return None;
            };
            let n = n as usize;
            let links = rest.get(4..4 + 2 * n)?;
            planes.push(Self {
                layer: (layer >= 0.0).then_some(layer as usize),
                pressure_sum_pa: pressure,
                fluid_cells: cells as usize,
                links: links
                    .chunks_exact(2)
                    .map(|l| (l[0] as u32, l[1] as u8))
                    .collect(),
            });
            rest = &rest[4 + 2 * n..];
        }
        Some(planes)
    }
}

/// The sums of the lattice's planes `local` (indices into `lattice`'s z range, in order), whose
/// node heights are those of the whole lattice's planes `global` (one per local plane), each
/// plane in parallel and the result in the given order: the pressure sums of the planes inside
/// one of `layers` (none without layers) and the links into bodies `0..bodies` (none for 0).
/// `global_nz` is the whole lattice's planes: a link leaving the local lattice in z wraps only
/// where the local lattice is the whole one and `grid` is periodic in z (a slab's halo planes
/// hold its neighbours' nodes).
#[allow(clippy::too_many_arguments)]
pub fn plane_sums(
    lattice: &LatticeD3Q15,
    grid: &Grid,
    layers: Option<&Layers>,
    bodies: usize,
    local: &[usize],
    global: &[usize],
    global_nz: usize,
) -> Vec<PlaneSums> {
    local
        .par_iter()
        .zip(global)
        .map(|(&z, &zg)| {
            let zc = grid.origin_m.z + (zg as f64 + 0.5) * grid.units.dx_m;
            let layer = layers.and_then(|l| l.index_of(zc));
            let (pressure_sum_pa, fluid_cells) = match layer {
                Some(_) => plane_pressure(lattice, grid, z),
                None => (0.0, 0),
            };
            let links = match bodies {
                0 => Vec::new(),
                b => plane_links(lattice, grid, z, global_nz, b),
            };
            PlaneSums {
                layer,
                pressure_sum_pa,
                fluid_cells,
                links,
            }
        })
        .collect()
}

/// The sums of every plane of the whole lattice.
pub fn whole_lattice_sums(
    lattice: &LatticeD3Q15,
    grid: &Grid,
    layers: Option<&Layers>,
    bodies: usize,
) -> Vec<PlaneSums> {
    let planes: Vec<usize> = (0..lattice.dims().nz).collect();
    plane_sums(
        lattice,
        grid,
        layers,
        bodies,
        &planes,
        &planes,
        planes.len(),
    )
}

fn plane_pressure(lattice: &LatticeD3Q15, grid: &Grid, z: usize) -> (f64, usize) {
    let dims = lattice.dims();
    let (mut plane, mut n) = (0.0, 0usize);
    for y in 0..dims.ny {
        for x in 0..dims.nx {
            let c = dims.index(x, y, z);
            if lattice.is_solid(c) {
                continue;
            }
            let rho = lattice.moments(c).density;
            plane += grid.units.pressure_pa((rho - 1.0) / 3.0);
            n += 1;
        }
    }
    (plane, n)
}

fn plane_links(
    lattice: &LatticeD3Q15,
    grid: &Grid,
    z: usize,
    global_nz: usize,
    bodies: usize,
) -> Vec<(u32, u8)> {
    let d = lattice.dims();
    let owners = lattice.owners();
    let wrap = |v: i64, n: usize, periodic: bool| -> Option<usize> {
        if (0..n as i64).contains(&v) {
            Some(v as usize)
        } else {
            periodic.then(|| v.rem_euclid(n as i64) as usize)
        }
    };
    let periodic_z = grid.periodic[2] && d.nz == global_nz;
    let mut found = Vec::new();
    for y in 0..d.ny {
        for x in 0..d.nx {
            if lattice.is_solid(d.index(x, y, z)) {
                continue;
            }
            for i in 1..15 {
                let e = D3Q15::E[i];
                if e[2] == 0 {
                    continue;
                }
                let (Some(xn), Some(yn), Some(zn)) = (
                    wrap(x as i64 + e[0] as i64, d.nx, grid.periodic[0]),
                    wrap(y as i64 + e[1] as i64, d.ny, grid.periodic[1]),
                    wrap(z as i64 + e[2] as i64, d.nz, periodic_z),
                ) else {
                    continue;
                };
                let o = owners[d.index(xn, yn, zn)];
                if (o as usize) < bodies {
                    found.push((o, i as u8));
                }
            }
        }
    }
    found
}

/// The lattice's layer values, combined from the planes.
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeLayers {
    /// Per layer, the mean over its planes with fluid of each plane's mean pressure (Pa), and
    /// its fluid cells ([`super::layer_pore_pressure_pa`]).
    pub pore_pressure: Vec<(f64, usize)>,
    /// Per body, the upward force of a uniform excess pressure of 1 Pa (m^2; N per Pa), the
    /// sum of 6 w_i e_iz dx^2 over its links (`uniform_pressure_lift_m2` in `measure`).
    pub lift_m2: Vec<f64>,
}

impl LatticeLayers {
    /// Combines `planes`, in the whole lattice's z order, for `layers` layers and `bodies`
    /// bodies (whose links the planes carry).
    pub fn combine(planes: &[PlaneSums], grid: &Grid, layers: usize, bodies: usize) -> Self {
        let mut sum = vec![0.0; layers];
        let mut counted = vec![0usize; layers];
        let mut cells = vec![0usize; layers];
        for p in planes {
            if let (Some(k), true) = (p.layer, p.fluid_cells > 0) {
                sum[k] += p.pressure_sum_pa / p.fluid_cells as f64;
                counted[k] += 1;
                cells[k] += p.fluid_cells;
            }
        }
        let pore_pressure = sum
            .iter()
            .zip(&counted)
            .zip(&cells)
            .map(|((s, &m), &n)| (if m > 0 { s / m as f64 } else { 0.0 }, n))
            .collect();
        let dx2 = grid.units.dx_m * grid.units.dx_m;
        let mut lift_m2 = vec![0.0; bodies];
        for (o, i) in planes.iter().flat_map(|p| &p.links) {
            let i = *i as usize;
            lift_m2[*o as usize] += 6.0 * D3Q15::W[i] * D3Q15::E[i][2] as f64 * dx2;
        }
        Self {
            pore_pressure,
            lift_m2,
        }
    }

    /// The values as plain numbers, for a broadcast.
    pub fn encode(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(2 * self.pore_pressure.len() + self.lift_m2.len());
        for &(p, n) in &self.pore_pressure {
            out.push(p);
            out.push(n as f64);
        }
        out.extend_from_slice(&self.lift_m2);
        out
    }

    /// The values [`LatticeLayers::encode`] wrote for `layers` layers, or `None` where `data`
    /// is too short.
    pub fn decode(data: &[f64], layers: usize) -> Option<Self> {
        let pressure = data.get(..2 * layers)?;
        Some(Self {
            pore_pressure: pressure
                .chunks_exact(2)
                .map(|c| (c[0], c[1] as usize))
                .collect(),
            lift_m2: data[2 * layers..].to_vec(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planes_and_layer_values_round_trip_through_their_encoding() {
        let planes = vec![
            PlaneSums {
                layer: Some(2),
                pressure_sum_pa: -1.25e-3,
                fluid_cells: 17,
                links: vec![(4, 7), (0, 14)],
            },
            PlaneSums {
                layer: None,
                pressure_sum_pa: 0.0,
                fluid_cells: 0,
                links: vec![],
            },
        ];
        let mut data = Vec::new();
        for p in &planes {
            p.encode(&mut data);
        }
        assert_eq!(PlaneSums::decode_all(&data), Some(planes));
        assert_eq!(PlaneSums::decode_all(&data[..data.len() - 1]), None);
        let values = LatticeLayers {
            pore_pressure: vec![(1.5, 3), (-0.1, 9)],
            lift_m2: vec![2e-8, -1e-9, 0.0],
        };
        assert_eq!(LatticeLayers::decode(&values.encode(), 2), Some(values));
    }
}
