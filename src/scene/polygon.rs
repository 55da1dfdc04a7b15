//! Planar polygons (convex or not) triangulated for the BVH by ear clipping, which covers
//! exactly the points the lecture's even-odd (crossing-number) test calls inside, for a
//! simple polygon. Non-planar and self-intersecting polygons are refused.

use glam::{Vec2, Vec3};

use super::Mesh;

/// Triangulates the simple planar polygon `vertices` (in order, either winding) into a
/// mesh whose vertex normals are all the polygon's normal (Newell's method, following the
/// winding by the right-hand rule).
pub(crate) fn triangulate(vertices: &[Vec3]) -> Result<Mesh, String> {
    let n = vertices.len();
    if n < 3 {
        return Err(format!("a polygon needs at least 3 vertices, not {n}"));
    }
    if let Some(i) = vertices.iter().position(|v| !v.is_finite()) {
        return Err(format!("vertex {i} is not finite"));
    }
    // Newell's normal: robust for non-convex polygons.
    let mut normal = Vec3::ZERO;
    for i in 0..n {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        normal += Vec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    let size = vertices
        .iter()
        .map(|v| (*v - vertices[0]).length())
        .fold(0.0f32, f32::max);
    // A figure eight's lobes cancel in Newell's sum: take the plane from the corners
    // instead, and let the self-intersection test below name the problem.
    let normal = normal
        .try_normalize()
        .filter(|n| size > 0.0 && n.is_finite())
        .or_else(|| {
            let spans = vertices.iter().map(|v| *v - vertices[0]);
            let widest = spans
                .clone()
                .max_by(|a, b| a.length().total_cmp(&b.length()))?;
            spans
                .map(|s| widest.cross(s))
                .max_by(|a, b| a.length().total_cmp(&b.length()))?
                .try_normalize()
        })
        .ok_or("the polygon has no area (its vertices are collinear or repeated)")?;
    let tolerance = 1e-4 * size;
    // The corner farthest from the plane through the centroid is the one to name: the
    // plane leans toward an outlier, so the first corner past the tolerance may be a
    // good one.
    let centroid = vertices.iter().copied().sum::<Vec3>() / vertices.len() as f32;
    let farthest = vertices
        .iter()
        .map(|v| normal.dot(*v - centroid).abs())
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1));
    let off_plane = vertices
        .iter()
        .any(|v| normal.dot(*v - vertices[0]).abs() > tolerance);
    if let Some((i, _)) = farthest.filter(|_| off_plane) {
        return Err(format!(
            "the polygon is not planar (vertex {i} is off its plane)"
        ));
    }
    // A 2D frame in the plane in which the polygon winds counter-clockwise.
    let axis_u = normal.any_orthonormal_vector();
    let axis_v = normal.cross(axis_u);
    let points: Vec<Vec2> = vertices
        .iter()
        .map(|v| {
            Vec2::new(
                (*v - vertices[0]).dot(axis_u),
                (*v - vertices[0]).dot(axis_v),
            )
        })
        .collect();
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if !adjacent
                && segments_cross(
                    points[i],
                    points[(i + 1) % n],
                    points[j],
                    points[(j + 1) % n],
                )
            {
                return Err(format!(
                    "the polygon intersects itself (edges {i} and {j} cross)"
                ));
            }
        }
    }
    let indices = ear_clip(&points)?;
    Ok(Mesh {
        positions: vertices.to_vec(),
        normals: vec![normal; n],
        indices,
        ..Mesh::default()
    })
}

fn cross(a: Vec2, b: Vec2) -> f32 {
    a.x * b.y - a.y * b.x
}

/// Whether segments `ab` and `cd` share a point (touching counts).
fn segments_cross(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let d1 = cross(b - a, c - a);
    let d2 = cross(b - a, d - a);
    let d3 = cross(d - c, a - c);
    let d4 = cross(d - c, b - c);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: Vec2, q: Vec2, r: Vec2| {
        cross(q - p, r - p) == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(a, b, c) || on(a, b, d) || on(c, d, a) || on(c, d, b)
}

/// Ear clipping of a simple counter-clockwise polygon.
fn ear_clip(points: &[Vec2]) -> Result<Vec<[u32; 3]>, String> {
    let mut remaining: Vec<usize> = (0..points.len()).collect();
    let mut triangles = Vec::new();
    while remaining.len() > 3 {
        let m = remaining.len();
        let ear = (0..m).find(|&k| {
            let (i, j, l) = (
                remaining[(k + m - 1) % m],
                remaining[k],
                remaining[(k + 1) % m],
            );
            let (a, b, c) = (points[i], points[j], points[l]);
            if cross(b - a, c - b) <= 0.0 {
                return false; // reflex or flat: not an ear
            }
            remaining
                .iter()
                .all(|&o| o == i || o == j || o == l || !inside_triangle(points[o], a, b, c))
        });
        let k = ear.ok_or("the polygon could not be triangulated (is it simple?)")?;
        let (i, j, l) = (
            remaining[(k + m - 1) % m],
            remaining[k],
            remaining[(k + 1) % m],
        );
        triangles.push([i as u32, j as u32, l as u32]);
        remaining.remove(k);
    }
    triangles.push([
        remaining[0] as u32,
        remaining[1] as u32,
        remaining[2] as u32,
    ]);
    Ok(triangles)
}

/// Whether `p` lies in the counter-clockwise triangle `abc` (its boundary included).
fn inside_triangle(p: Vec2, a: Vec2, b: Vec2, c: Vec2) -> bool {
    cross(b - a, p - a) >= 0.0 && cross(c - b, p - b) >= 0.0 && cross(a - c, p - c) >= 0.0
}
