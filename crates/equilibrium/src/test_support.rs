//! Helpers shared by the crate's unit tests.

use cablespace_model::rng::Rng;
use nalgebra::Vector3;

/// A random unit vector, uniform on the sphere (rejection from the cube).
pub(crate) fn unit(rng: &mut Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(rng.unit(), rng.unit(), rng.unit()) * 2.0 - Vector3::repeat(1.0);
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            return v / n;
        }
    }
}
