//! Tangents for normal maps where a mesh has none: MikkTSpace (Mikkelsen, "Simulation of
//! Wrinkled Surfaces Revisited", 2008), the algorithm glTF 2.0 names for them (§3.7.2.1),
//! through the `mikktspace` crate.

use glam::{Vec2, Vec3, Vec4};

use super::Mesh;

struct Geometry<'m> {
    mesh: &'m Mesh,
    uvs: &'m [Vec2],
    /// One per triangle corner: MikkTSpace gives a tangent per corner.
    corner_tangents: Vec<Vec4>,
}

impl mikktspace::Geometry for Geometry<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.mesh.indices[face][vert] as usize].into()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.normals[self.mesh.indices[face][vert] as usize].into()
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.uvs[self.mesh.indices[face][vert] as usize].into()
    }

    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.corner_tangents[face * 3 + vert] = Vec4::from(tangent);
    }
}

/// Fills `mesh.tangents` from its normals and texture coordinates set `tex_coord`. A
/// vertex shared by corners whose tangents differ (a UV seam welded in the file) keeps the
/// sum of theirs, normalised; a mesh without those coordinates gets none.
pub(crate) fn generate(mesh: &mut Mesh, tex_coord: u32) {
    let uvs = if tex_coord == 1 {
        &mesh.uvs1
    } else {
        &mesh.uvs
    };
    if uvs.len() != mesh.positions.len() || mesh.normals.len() != mesh.positions.len() {
        return;
    }
    let mut geometry = Geometry {
        mesh,
        uvs,
        corner_tangents: vec![Vec4::ZERO; mesh.indices.len() * 3],
    };
    if !mikktspace::generate_tangents(&mut geometry) {
        return;
    }
    let mut sums = vec![Vec4::ZERO; mesh.positions.len()];
    for (corner, tangent) in geometry.corner_tangents.iter().enumerate() {
        let vertex = mesh.indices[corner / 3][corner % 3] as usize;
        sums[vertex] += tangent.truncate().extend(tangent.w);
    }
    let tangents = sums
        .into_iter()
        .map(|sum| {
            let xyz: Vec3 = sum.truncate().normalize_or_zero();
            // MikkTSpace's bitangent points toward +v with v up; glTF's v points down
            // the image while its normal maps' +Y points up it, so the sign turns.
            let w = if sum.w < 0.0 { 1.0 } else { -1.0 };
            if xyz == Vec3::ZERO {
                Vec4::ZERO
            } else {
                xyz.extend(w)
            }
        })
        .collect();
    mesh.tangents = tangents;
}
