//! [`Scene`]: everything a person looks at after a run, as plain serde data, plus the helpers
//! that derive what the viewer and the preview need (boundary faces by part, part statistics,
//! faces between parts) from the tet mesh, so the caller passes little.
//!
//! Every stage after the mesh is optional (`None` = "not run", shown as such, never faked).
//! [`Scene::validate`] checks every index and coordinate and names the first bad element;
//! [`super::html`] and [`super::preview_png`] call it before touching the data.
//!
//! Costs: [`Scene::from_tet_mesh`] and [`Scene::part_interfaces`] are O(T log T) (one face
//! sort, through [`TetMesh::adjacency`]); the other helpers are O(T + F) for T tets and F
//! boundary triangles.

use crate::error::{Error, Result};
use crate::math::{pairwise_sum, tet_volume, Aabb, Point};
use crate::mesh::{Surface, TetMesh, NONE};
use serde::{Deserialize, Serialize};

/// The data of one run, for the HTML viewer and the PNG preview.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Shown as the page title and in the preview.
    pub title: String,
    /// Vertex positions of the tet mesh (or of the surface, when there are no tets).
    pub positions: Vec<Point>,
    /// Positively oriented tets (empty for a surface-only scene).
    pub tets: Vec<[u32; 4]>,
    /// Outward-oriented boundary triangles (ids into `positions`).
    pub boundary: Vec<[u32; 3]>,
    /// The tet each boundary triangle is a face of (same length as `boundary` when `tets` is
    /// non-empty; empty otherwise).
    pub boundary_tet: Vec<u32>,
    /// The star decomposition (`None`: not run).
    pub parts: Option<ScenePartition>,
    /// The guards (`None`: not run).
    pub guards: Option<Vec<SceneGuard>>,
    /// The curve skeleton (`None`: not run).
    pub skeleton: Option<SceneSkeleton>,
    /// Guard candidate points (`None`: not run).
    pub candidates: Option<Vec<Point>>,
    /// Ball maps of (some) parts (`None`: the stage was not run; `Some` with fewer maps than
    /// parts: the remaining parts have none).
    pub ball_maps: Option<Vec<SceneBallMap>>,
    /// Rows of the side panel (guards vs lower bound, parts, certificates, timings, ...).
    pub summary: Vec<SummaryRow>,
    /// Initial camera.
    pub view: ViewHints,
}

/// The part of every tet.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ScenePartition {
    /// `part_of_tet[t]` < `count`.
    pub part_of_tet: Vec<u32>,
    /// Number of parts.
    pub count: u32,
    /// Optional text per part for the legend (empty, or `count` entries), e.g.
    /// "certified strict".
    pub notes: Vec<String>,
}

/// A guard point and, when the decomposition ran, the part it guards.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneGuard {
    pub position: Point,
    pub part: Option<u32>,
}

/// A curve skeleton as a graph.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneSkeleton {
    pub nodes: Vec<Point>,
    pub edges: Vec<[u32; 2]>,
}

/// The ball map of one part: the part's tets over its own vertex ids, with each vertex's
/// position in the model and on the unit ball.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneBallMap {
    /// The part (< partition count).
    pub part: u32,
    /// Model-space position of each part vertex (used to slice by the viewer's clipping plane).
    pub positions: Vec<Point>,
    /// Ball coordinates of each part vertex (same order as `positions`).
    pub ball: Vec<Point>,
    /// The part's tets over `0..positions.len()`.
    pub tets: Vec<[u32; 4]>,
}

/// One row of the side panel.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SummaryRow {
    pub name: String,
    pub value: String,
}

/// Which model axis points up on screen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum UpAxis {
    #[default]
    Y,
    Z,
}

/// Initial camera: orbit angles around the bounding-box centre.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ViewHints {
    pub up: UpAxis,
    /// Rotation about the up axis, degrees (0: looking along −front).
    pub azimuth_deg: f64,
    /// Height above the horizontal plane, degrees.
    pub elevation_deg: f64,
}

impl Default for ViewHints {
    /// A 3/4 view from the front-right, slightly above.
    fn default() -> Self {
        ViewHints {
            up: UpAxis::Y,
            azimuth_deg: 35.0,
            elevation_deg: 22.0,
        }
    }
}

/// Derived per-part numbers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartStats {
    pub tets: usize,
    /// Sum of signed tet volumes (measurement).
    pub volume: f64,
    /// Volume-weighted centroid (vertex average when the volume is zero).
    pub centroid: Point,
    /// Boundary triangles of the solid that belong to the part.
    pub boundary_triangles: usize,
    /// Bounding box of the part's tets (of the boundary, without tets).
    pub bbox: Aabb,
}

/// A face between two different parts, oriented outward from `part` (each such face appears
/// once per side).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct InterfaceFace {
    pub vertices: [u32; 3],
    pub tet: u32,
    pub part: u32,
}

fn bad(msg: String) -> Error {
    Error::invalid("report scene", msg)
}

fn finite(p: &Point) -> bool {
    p.iter().all(|c| c.is_finite())
}

impl Scene {
    /// A scene of a tet mesh: positions, tets and the boundary (derived by face adjacency).
    /// Fails on out-of-range indices or a face shared by more than two tets.
    pub fn from_tet_mesh(title: impl Into<String>, mesh: &TetMesh) -> Result<Scene> {
        let n = mesh.positions.len();
        for (t, tet) in mesh.tets.iter().enumerate() {
            if let Some(&v) = tet.iter().find(|&&v| v as usize >= n) {
                return Err(bad(format!(
                    "tet {t} references vertex {v} but there are {n} vertices"
                )));
            }
        }
        let adj = mesh.adjacency()?;
        let mut boundary = Vec::with_capacity(adj.boundary_faces.len());
        let mut boundary_tet = Vec::with_capacity(adj.boundary_faces.len());
        for &(t, i) in &adj.boundary_faces {
            boundary.push(mesh.face(t as usize, i as usize));
            boundary_tet.push(t);
        }
        let scene = Scene {
            title: title.into(),
            positions: mesh.positions.clone(),
            tets: mesh.tets.clone(),
            boundary,
            boundary_tet,
            ..Scene::default()
        };
        scene.validate()?;
        Ok(scene)
    }

    /// A surface-only scene (no tets: no clipping interior, no decomposition).
    pub fn from_surface(title: impl Into<String>, surface: &Surface) -> Result<Scene> {
        let scene = Scene {
            title: title.into(),
            positions: surface.positions.clone(),
            boundary: surface.triangles.clone(),
            ..Scene::default()
        };
        scene.validate()?;
        Ok(scene)
    }

    /// Attach the decomposition; the part count is `max + 1` of `part_of_tet`.
    pub fn with_parts(mut self, part_of_tet: Vec<u32>) -> Result<Scene> {
        let count = part_of_tet.iter().map(|&p| p as u64 + 1).max().unwrap_or(0);
        if count > part_of_tet.len() as u64 {
            return Err(bad(format!(
                "part id {} for {} tets (part ids must be dense: 0..parts)",
                count - 1,
                part_of_tet.len()
            )));
        }
        self.parts = Some(ScenePartition {
            part_of_tet,
            count: count as u32,
            notes: Vec::new(),
        });
        self.validate()?;
        Ok(self)
    }

    /// Attach one legend note per part (e.g. certificate, ball-map quality).
    pub fn with_part_notes(mut self, notes: Vec<String>) -> Result<Scene> {
        match &mut self.parts {
            Some(p) => p.notes = notes,
            None => return Err(bad("part notes given but no decomposition".into())),
        }
        self.validate()?;
        Ok(self)
    }

    /// Attach the guards.
    pub fn with_guards(mut self, guards: Vec<SceneGuard>) -> Result<Scene> {
        self.guards = Some(guards);
        self.validate()?;
        Ok(self)
    }

    /// Attach guards given as points, with the part each guards (`parts[i]` for guard `i`,
    /// or all `None` when `parts` is empty).
    pub fn with_guard_points(self, points: &[Point], parts: &[u32]) -> Result<Scene> {
        if !parts.is_empty() && parts.len() != points.len() {
            return Err(bad(format!(
                "{} guards but {} guard parts",
                points.len(),
                parts.len()
            )));
        }
        let guards = points
            .iter()
            .enumerate()
            .map(|(i, &position)| SceneGuard {
                position,
                part: parts.get(i).copied(),
            })
            .collect();
        self.with_guards(guards)
    }

    /// Attach the curve skeleton.
    pub fn with_skeleton(mut self, nodes: Vec<Point>, edges: Vec<[u32; 2]>) -> Result<Scene> {
        self.skeleton = Some(SceneSkeleton { nodes, edges });
        self.validate()?;
        Ok(self)
    }

    /// Attach the guard candidates.
    pub fn with_candidates(mut self, candidates: Vec<Point>) -> Result<Scene> {
        self.candidates = Some(candidates);
        self.validate()?;
        Ok(self)
    }

    /// Mark the ball-map stage as run and attach these maps (possibly fewer than parts).
    pub fn with_ball_maps(mut self, maps: Vec<SceneBallMap>) -> Result<Scene> {
        self.ball_maps = Some(maps);
        self.validate()?;
        Ok(self)
    }

    /// Add one ball map (marks the stage as run).
    pub fn with_ball_map(mut self, map: SceneBallMap) -> Result<Scene> {
        self.ball_maps.get_or_insert_with(Vec::new).push(map);
        self.validate()?;
        Ok(self)
    }

    /// Append a summary row.
    pub fn row(mut self, name: impl Into<String>, value: impl Into<String>) -> Scene {
        self.summary.push(SummaryRow {
            name: name.into(),
            value: value.into(),
        });
        self
    }

    /// Number of parts (0 when the decomposition was not run).
    pub fn part_count(&self) -> usize {
        self.parts.as_ref().map_or(0, |p| p.count as usize)
    }

    /// Check every index and coordinate; the error names the first bad element.
    pub fn validate(&self) -> Result<()> {
        let n = self.positions.len();
        if let Some(v) = self.positions.iter().position(|p| !finite(p)) {
            return Err(bad(format!(
                "vertex {v} has a non-finite coordinate {:?}",
                self.positions[v]
            )));
        }
        for (t, tet) in self.tets.iter().enumerate() {
            if let Some(&v) = tet.iter().find(|&&v| v as usize >= n) {
                return Err(bad(format!(
                    "tet {t} references vertex {v} but there are {n} vertices"
                )));
            }
        }
        for (f, tri) in self.boundary.iter().enumerate() {
            if let Some(&v) = tri.iter().find(|&&v| v as usize >= n) {
                return Err(bad(format!(
                    "boundary triangle {f} references vertex {v} but there are {n} vertices"
                )));
            }
        }
        if self.tets.is_empty() {
            if !self.boundary_tet.is_empty() {
                return Err(bad("boundary_tet is given but there are no tets".into()));
            }
        } else {
            if self.boundary_tet.len() != self.boundary.len() {
                return Err(bad(format!(
                    "{} boundary triangles but {} boundary_tet entries",
                    self.boundary.len(),
                    self.boundary_tet.len()
                )));
            }
            if let Some(f) = self
                .boundary_tet
                .iter()
                .position(|&t| t as usize >= self.tets.len())
            {
                return Err(bad(format!(
                    "boundary triangle {f} belongs to tet {} but there are {} tets",
                    self.boundary_tet[f],
                    self.tets.len()
                )));
            }
        }
        let parts = self.part_count();
        if let Some(p) = &self.parts {
            if self.tets.is_empty() {
                return Err(bad("a decomposition is given but there are no tets".into()));
            }
            if p.part_of_tet.len() != self.tets.len() {
                return Err(bad(format!(
                    "part_of_tet has {} entries for {} tets",
                    p.part_of_tet.len(),
                    self.tets.len()
                )));
            }
            if p.count as usize > self.tets.len() {
                return Err(bad(format!(
                    "{} parts for {} tets (part ids must be dense: 0..parts)",
                    p.count,
                    self.tets.len()
                )));
            }
            if let Some(t) = p.part_of_tet.iter().position(|&q| q >= p.count) {
                return Err(bad(format!(
                    "tet {t} is in part {} but there are {} parts",
                    p.part_of_tet[t], p.count
                )));
            }
            if !p.notes.is_empty() && p.notes.len() != p.count as usize {
                return Err(bad(format!(
                    "{} part notes for {} parts",
                    p.notes.len(),
                    p.count
                )));
            }
        }
        if let Some(guards) = &self.guards {
            for (i, g) in guards.iter().enumerate() {
                if !finite(&g.position) {
                    return Err(bad(format!(
                        "guard {i} has a non-finite coordinate {:?}",
                        g.position
                    )));
                }
                if let Some(q) = g.part {
                    if q as usize >= parts {
                        return Err(bad(format!(
                            "guard {i} guards part {q} but there are {parts} parts"
                        )));
                    }
                }
            }
        }
        if let Some(s) = &self.skeleton {
            if let Some(v) = s.nodes.iter().position(|p| !finite(p)) {
                return Err(bad(format!(
                    "skeleton node {v} has a non-finite coordinate"
                )));
            }
            for (e, edge) in s.edges.iter().enumerate() {
                if let Some(&v) = edge.iter().find(|&&v| v as usize >= s.nodes.len()) {
                    return Err(bad(format!(
                        "skeleton edge {e} references node {v} but there are {} nodes",
                        s.nodes.len()
                    )));
                }
            }
        }
        if let Some(c) = &self.candidates {
            if let Some(v) = c.iter().position(|p| !finite(p)) {
                return Err(bad(format!("candidate {v} has a non-finite coordinate")));
            }
        }
        if let Some(maps) = &self.ball_maps {
            let mut seen = vec![false; parts];
            for (m, map) in maps.iter().enumerate() {
                let what = format!("ball map {m} (part {})", map.part);
                if map.part as usize >= parts {
                    return Err(bad(format!("{what}: there are {parts} parts")));
                }
                if std::mem::replace(&mut seen[map.part as usize], true) {
                    return Err(bad(format!("{what}: a second ball map of the same part")));
                }
                map.check(&what)?;
            }
        }
        Ok(())
    }

    /// Bounding box of the vertices used by the boundary (all vertices if there is none).
    pub fn bbox(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for tri in &self.boundary {
            for &v in tri {
                b.grow(&self.positions[v as usize]);
            }
        }
        if b.min[0] > b.max[0] {
            b = Aabb::of_points(&self.positions);
        }
        b
    }

    /// The part of each boundary triangle (all 0 when the decomposition was not run).
    pub fn triangle_parts(&self) -> Vec<u32> {
        match &self.parts {
            Some(p) => self
                .boundary_tet
                .iter()
                .map(|&t| p.part_of_tet[t as usize])
                .collect(),
            None => vec![0; self.boundary.len()],
        }
    }

    /// Boundary triangle ids of each part, ascending (one list of all triangles when the
    /// decomposition was not run).
    pub fn boundary_by_part(&self) -> Vec<Vec<u32>> {
        let mut out = vec![Vec::new(); self.part_count().max(1)];
        for (f, &p) in self.triangle_parts().iter().enumerate() {
            out[p as usize].push(f as u32);
        }
        out
    }

    /// Tets, volume, centroid and boundary triangles of each part (one entry for the whole
    /// solid when the decomposition was not run).
    pub fn part_stats(&self) -> Vec<PartStats> {
        let k = self.part_count().max(1);
        let part = |t: usize| self.parts.as_ref().map_or(0, |p| p.part_of_tet[t] as usize);
        let mut vols: Vec<Vec<f64>> = vec![Vec::new(); k];
        let mut moments: Vec<[Vec<f64>; 3]> = vec![[Vec::new(), Vec::new(), Vec::new()]; k];
        let mut vsum = vec![[0.0f64; 3]; k];
        let mut stats = vec![
            PartStats {
                tets: 0,
                volume: 0.0,
                centroid: [0.0; 3],
                boundary_triangles: 0,
                bbox: Aabb::EMPTY,
            };
            k
        ];
        for (t, tet) in self.tets.iter().enumerate() {
            let c: Vec<&Point> = tet.iter().map(|&v| &self.positions[v as usize]).collect();
            let vol = tet_volume(c[0], c[1], c[2], c[3]);
            let p = part(t);
            stats[p].tets += 1;
            for q in &c {
                stats[p].bbox.grow(q);
            }
            vols[p].push(vol);
            for a in 0..3 {
                let m = (c[0][a] + c[1][a] + c[2][a] + c[3][a]) * 0.25;
                moments[p][a].push(m * vol);
                vsum[p][a] += m;
            }
        }
        for &p in &self.triangle_parts() {
            stats[p as usize].boundary_triangles += 1;
        }
        for p in 0..k {
            let vol = pairwise_sum(&vols[p]);
            stats[p].volume = vol;
            stats[p].centroid = if vol != 0.0 && vol.is_finite() {
                [0, 1, 2].map(|a| pairwise_sum(&moments[p][a]) / vol)
            } else if stats[p].tets > 0 {
                [0, 1, 2].map(|a| vsum[p][a] / stats[p].tets as f64)
            } else {
                self.bbox().center()
            };
        }
        if self.tets.is_empty() {
            stats[0].centroid = self.bbox().center();
            stats[0].bbox = self.bbox();
        }
        stats
    }

    /// Volume-weighted centroid of the whole solid (bounding-box centre without tets).
    pub fn centroid(&self) -> Point {
        let stats = self.part_stats();
        let vol: f64 = stats.iter().map(|s| s.volume).sum();
        if self.tets.is_empty() || vol == 0.0 || !vol.is_finite() {
            return self.bbox().center();
        }
        [0, 1, 2].map(|a| stats.iter().map(|s| s.centroid[a] * s.volume).sum::<f64>() / vol)
    }

    /// Faces between two different parts, each side oriented outward from its own part,
    /// in (tet, local face) order. Empty without a decomposition.
    pub fn part_interfaces(&self) -> Result<Vec<InterfaceFace>> {
        let Some(p) = &self.parts else {
            return Ok(Vec::new());
        };
        let mesh = TetMesh {
            positions: Vec::new(),
            tets: self.tets.clone(),
            labels: None,
        };
        let adj = mesh.adjacency()?;
        let mut out = Vec::new();
        for (t, nb) in adj.neighbors.iter().enumerate() {
            for (i, &n) in nb.iter().enumerate() {
                if n != NONE && p.part_of_tet[n as usize] != p.part_of_tet[t] {
                    out.push(InterfaceFace {
                        vertices: mesh.face(t, i),
                        tet: t as u32,
                        part: p.part_of_tet[t],
                    });
                }
            }
        }
        Ok(out)
    }

    /// The ball map of part `part`, if any.
    pub fn ball_map_of(&self, part: u32) -> Option<&SceneBallMap> {
        self.ball_maps.as_ref()?.iter().find(|m| m.part == part)
    }
}

impl SceneBallMap {
    /// The ball map of a part given as its own tet mesh (model positions) and the ball
    /// coordinates of its vertices in the same order.
    pub fn from_part(part: u32, part_mesh: &TetMesh, ball: Vec<Point>) -> Result<SceneBallMap> {
        let map = SceneBallMap {
            part,
            positions: part_mesh.positions.clone(),
            ball,
            tets: part_mesh.tets.clone(),
        };
        map.check(&format!("ball map of part {part}"))?;
        Ok(map)
    }

    /// The ball map of part `part` given over global mesh ids: the part's tets (global vertex
    /// ids), global model positions, and the ball coordinates of each global vertex the tets
    /// use (`ball_of(v)`). Vertices are renumbered compactly in order of first use.
    pub fn from_global(
        part: u32,
        tets: impl IntoIterator<Item = [u32; 4]>,
        positions: &[Point],
        mut ball_of: impl FnMut(u32) -> Point,
    ) -> Result<SceneBallMap> {
        let mut local = std::collections::HashMap::new();
        let mut map = SceneBallMap {
            part,
            ..SceneBallMap::default()
        };
        for (t, tet) in tets.into_iter().enumerate() {
            let mut lt = [0u32; 4];
            for k in 0..4 {
                let v = tet[k];
                let Some(p) = positions.get(v as usize) else {
                    return Err(bad(format!(
                        "ball map of part {part}: tet {t} references vertex {v} but there are {} vertices",
                        positions.len()
                    )));
                };
                lt[k] = *local.entry(v).or_insert_with(|| {
                    map.positions.push(*p);
                    map.ball.push(ball_of(v));
                    (map.positions.len() - 1) as u32
                });
            }
            map.tets.push(lt);
        }
        map.check(&format!("ball map of part {part}"))?;
        Ok(map)
    }

    fn check(&self, what: &str) -> Result<()> {
        if self.ball.len() != self.positions.len() {
            return Err(bad(format!(
                "{what}: {} ball coordinates for {} vertices",
                self.ball.len(),
                self.positions.len()
            )));
        }
        if let Some(v) = self.positions.iter().position(|p| !finite(p)) {
            return Err(bad(format!(
                "{what}: vertex {v} has a non-finite coordinate"
            )));
        }
        if let Some(v) = self.ball.iter().position(|p| !finite(p)) {
            return Err(bad(format!(
                "{what}: ball coordinate {v} is not finite: {:?}",
                self.ball[v]
            )));
        }
        let n = self.positions.len();
        for (t, tet) in self.tets.iter().enumerate() {
            if let Some(&v) = tet.iter().find(|&&v| v as usize >= n) {
                return Err(bad(format!(
                    "{what}: tet {t} references vertex {v} but there are {n} vertices"
                )));
            }
        }
        Ok(())
    }
}
