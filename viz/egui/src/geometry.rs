//! The float32 formulas the debugger recomputes for display, mirrored from reference/spec/geometry.py.
//!
//! Only the candidate distances in the search window are recomputed (the trace records just the
//! chosen neighbour's distance). They follow the reference operation for operation: boxes scaled by
//! 2^-E into the normalised frame, the union by min/max, and SA = 2*((dx*dy + dy*dz) + dz*dx) in
//! f32 (Rust never contracts these into FMA), so the chosen candidate's value equals the trace's
//! `iterations/distance` bit for bit; the tests check that on every slot of the fixtures.

/// s = 2^-E as a float32; exact because the reference clamps E to +-126.
pub fn frame_scale(exponent: i32) -> f32 {
    (2.0f64).powi(-exponent) as f32
}

/// SA = 2*((dx*dy + dy*dz) + dz*dx) of a box in the normalised frame (geometry.surface_area_xyz).
pub fn surface_area(lo: [f32; 3], hi: [f32; 3]) -> f32 {
    let (dx, dy, dz) = (hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    2.0f32 * ((dx * dy + dy * dz) + dz * dx)
}

/// d(i, j) = SA(box_i ∪ box_j) with both boxes, given in input coordinates, scaled by `s` first
/// (sequential.distance on frame boxes; scaling by a power of two commutes with min and max).
pub fn distance(a_lo: [f32; 3], a_hi: [f32; 3], b_lo: [f32; 3], b_hi: [f32; 3], s: f32) -> f32 {
    let lo = std::array::from_fn(|k| {
        let (a, b) = (a_lo[k] * s, b_lo[k] * s);
        if a < b { a } else { b }
    });
    let hi = std::array::from_fn(|k| {
        let (a, b) = (a_hi[k] * s, b_hi[k] * s);
        if a > b { a } else { b }
    });
    surface_area(lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_is_a_power_of_two() {
        assert_eq!(frame_scale(0), 1.0);
        assert_eq!(frame_scale(3), 0.125);
        assert_eq!(frame_scale(-126), 2.0f32.powi(126));
        assert_eq!(frame_scale(126), f32::from_bits(0x0080_0000));
    }

    #[test]
    fn unit_cube_and_union() {
        assert_eq!(surface_area([0.0; 3], [1.0; 3]), 6.0);
        let d = distance([0.0; 3], [1.0; 3], [1.0, 0.0, 0.0], [2.0, 1.0, 1.0], 1.0);
        assert_eq!(d, 10.0);
        assert_eq!(distance([0.0; 3], [2.0; 3], [0.0; 3], [2.0; 3], 0.5), 6.0);
    }
}
