//! The workspace grid (docs/model.md §7, eqs. 27–28).

use nalgebra::Vector3;

/// A regular grid on a box, ends included: `x_i = min_x + i (max_x − min_x)/n_x`, i = 0..n_x.
/// `n = 0` on an axis gives a single layer at `min`. Point index `i + (n_x+1)(j + (n_y+1) k)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Box min (F0).
    pub min: Vector3<f64>,
    /// Box max (F0).
    pub max: Vector3<f64>,
    /// Divisions (n_x, n_y, n_z).
    pub divisions: [u32; 3],
}

/// Most grid points accepted (keeps per-arrangement work and memory bounded).
pub const MAX_GRID_POINTS: u64 = 50_000_000;

impl Grid {
    /// A grid; refuses more than [`MAX_GRID_POINTS`] points.
    pub fn new(min: Vector3<f64>, max: Vector3<f64>, divisions: [u32; 3]) -> Result<Grid, String> {
        let g = Grid {
            min,
            max,
            divisions,
        };
        // Checked: (2^32)^3 points would wrap a u64 to 0.
        let n = divisions
            .iter()
            .try_fold(1u64, |n, &d| n.checked_mul(d as u64 + 1));
        match n {
            Some(n) if n <= MAX_GRID_POINTS => {}
            _ => {
                return Err(format!(
                    "{divisions:?} divisions give {} grid points; at most {MAX_GRID_POINTS} are \
                     supported",
                    n.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string())
                ));
            }
        }
        Ok(g)
    }

    fn len_u64(&self) -> u64 {
        self.divisions.iter().map(|&d| d as u64 + 1).product()
    }

    /// Number of points (n_x+1)(n_y+1)(n_z+1).
    pub fn len(&self) -> usize {
        self.len_u64() as usize
    }

    /// Never true: a grid has at least one point.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Coordinate `i` along axis `axis`.
    pub fn coord(&self, axis: usize, i: u32) -> f64 {
        let n = self.divisions[axis];
        if n == 0 {
            self.min[axis]
        } else if i == n {
            self.max[axis]
        } else {
            self.min[axis] + i as f64 * (self.max[axis] - self.min[axis]) / n as f64
        }
    }

    /// Point of index `idx` (docs/model.md §7 order: x fastest).
    pub fn point(&self, idx: usize) -> Vector3<f64> {
        let nx = self.divisions[0] as usize + 1;
        let ny = self.divisions[1] as usize + 1;
        let i = idx % nx;
        let j = (idx / nx) % ny;
        let k = idx / (nx * ny);
        Vector3::new(
            self.coord(0, i as u32),
            self.coord(1, j as u32),
            self.coord(2, k as u32),
        )
    }

    /// All points in index order.
    pub fn points(&self) -> impl ExactSizeIterator<Item = Vector3<f64>> + '_ {
        (0..self.len()).map(|i| self.point(i))
    }

    /// Index of the point nearest the box centre.
    pub fn center_index(&self) -> usize {
        let c = (self.min + self.max) * 0.5;
        (0..self.len())
            .min_by(|&a, &b| {
                let da = (self.point(a) - c).norm_squared();
                let db = (self.point(b) - c).norm_squared();
                da.total_cmp(&db).then(a.cmp(&b))
            })
            .unwrap_or(0)
    }
}

/// Parses `--divisions N` or `NX,NY,NZ`.
pub fn parse_divisions(s: &str) -> Result<[u32; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let parse = |p: &str| -> Result<u32, String> {
        p.parse::<u32>().map_err(|_| {
            if !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()) {
                return format!("`{p}` is too large: a grid has at most {MAX_GRID_POINTS} points");
            }
            format!("`{p}` is not a non-negative integer (divisions: N or NX,NY,NZ, e.g. 10 or 20,20,10)")
        })
    };
    match parts.as_slice() {
        [n] => {
            let n = parse(n)?;
            Ok([n, n, n])
        }
        [x, y, z] => Ok([parse(x)?, parse(y)?, parse(z)?]),
        _ => Err(format!(
            "`{s}`: give one number or three comma-separated numbers (N or NX,NY,NZ)"
        )),
    }
}
