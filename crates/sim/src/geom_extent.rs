//! Where a geom's geometry reaches in the world (after `mj_forward`): a mesh by its vertices,
//! any other geom by its bounding box in its own frame (MuJoCo's `geom_aabb`, which is loose
//! for a mesh turned off its principal axes: a PR2's base stood 24 cm too high by it).

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;

/// The world positions of geom `g`'s vertices if it is a mesh.
fn mesh_vertices<'a, M: ModelType>(
    model: &'a MjModel,
    data: &'a MjData<M>,
    g: usize,
) -> Option<impl Iterator<Item = [f64; 3]> + 'a> {
    let mesh = model.geom_dataid()[g];
    if model.geom_type()[g] != MjtGeomBase::mjGEOM_MESH || mesh < 0 {
        return None;
    }
    let (adr, num) = (
        model.mesh_vertadr()[mesh as usize] as usize,
        model.mesh_vertnum()[mesh as usize] as usize,
    );
    let (xpos, xmat) = (data.geom_xpos()[g], data.geom_xmat()[g]);
    Some(model.mesh_vert()[adr..adr + num].iter().map(move |v| {
        std::array::from_fn(|i| {
            let r = &xmat[3 * i..3 * i + 3];
            xpos[i] + r[0] * f64::from(v[0]) + r[1] * f64::from(v[1]) + r[2] * f64::from(v[2])
        })
    }))
}

/// The largest (x − from) · dir over geom `g`'s bounding box in its own frame (centre c, half
/// sizes h, orientation R): (x_g + R c − from) · dir + Σ_k |(Rᵀ dir)_k| h_k.
fn box_reach<M: ModelType>(
    model: &MjModel,
    data: &MjData<M>,
    g: usize,
    from: [f64; 3],
    dir: [f64; 3],
) -> f64 {
    let (aabb, xpos, xmat) = (
        &model.geom_aabb()[g],
        &data.geom_xpos()[g],
        &data.geom_xmat()[g],
    );
    let (c, h) = (&aabb[..3], &aabb[3..]);
    let centre: f64 = (0..3)
        .map(|i| {
            let r = &xmat[3 * i..3 * i + 3];
            (xpos[i] + r[0] * c[0] + r[1] * c[1] + r[2] * c[2] - from[i]) * dir[i]
        })
        .sum();
    // (Rᵀ dir)_k: column k of R (row-major) is the geom's axis k.
    let half: f64 = (0..3)
        .map(|k| (0..3).map(|i| xmat[3 * i + k] * dir[i]).sum::<f64>().abs() * h[k])
        .sum();
    centre + half
}

/// The world-aligned box (lowest corner, highest corner; m) around geom `g`'s bounding box in
/// its own frame (loose for a mesh turned off its principal axes; see [`geom_world_extent`]).
pub(crate) fn geom_world_box<M: ModelType>(
    model: &MjModel,
    data: &MjData<M>,
    g: usize,
) -> [[f64; 3]; 2] {
    let mut out = [[0.0; 3]; 2];
    for i in 0..3 {
        let mut e = [0.0; 3];
        e[i] = 1.0;
        out[1][i] = box_reach(model, data, g, [0.0; 3], e);
        e[i] = -1.0;
        out[0][i] = -box_reach(model, data, g, [0.0; 3], e);
    }
    out
}

/// [`geom_world_box`], exact for a mesh: the box around its vertices where they are.
pub(crate) fn geom_world_extent<M: ModelType>(
    model: &MjModel,
    data: &MjData<M>,
    g: usize,
) -> [[f64; 3]; 2] {
    let Some(vertices) = mesh_vertices(model, data, g) else {
        return geom_world_box(model, data, g);
    };
    let mut out = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
    for w in vertices {
        for i in 0..3 {
            out[0][i] = out[0][i].min(w[i]);
            out[1][i] = out[1][i].max(w[i]);
        }
    }
    if out[0][0].is_finite() {
        out
    } else {
        geom_world_box(model, data, g)
    }
}

/// How far (m) geom `g` reaches from the point `from` along the unit direction `dir`: the
/// largest (x − from) · dir over a mesh's vertices, or over another geom's bounding box.
pub(crate) fn geom_reach<M: ModelType>(
    model: &MjModel,
    data: &MjData<M>,
    g: usize,
    from: [f64; 3],
    dir: [f64; 3],
) -> f64 {
    match mesh_vertices(model, data, g) {
        Some(vertices) => vertices
            .map(|w| (0..3).map(|i| (w[i] - from[i]) * dir[i]).sum::<f64>())
            .fold(f64::NEG_INFINITY, f64::max),
        None => box_reach(model, data, g, from, dir),
    }
}
