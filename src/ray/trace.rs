//! Whitted-style ray tracing on the host, in f64: the oracle of the ray
//! caster's effects (mirrors, refraction, shadow rays).
//!
//! At each hit the colour is the local lighting (the shared f64 model, each
//! shadowing light tested by a shadow ray) plus Kr times the light along
//! the mirror ray plus Kt times the light along the refracted ray, down to
//! the scene's depth (`Scene3D::ray_depth`: bounces after the primary ray;
//! at the last level only the local term is left). A miss returns the
//! background colour.
//!
//! Choices the GPU twin copies:
//! - Media are tracked by entering and leaving: a ray carries the stack of
//!   refracting objects it is inside, innermost last, so a sphere in a
//!   sphere bends by the ratio of their indices whatever the normals say.
//!   Crossing into an equal index (a ratio of exactly 1) is no interface:
//!   the same ray goes on from the hit (same origin, direction and range,
//!   past the hit's t), so an eta = 1 surface changes nothing bit for bit.
//!   That step counts as a bounce like any other.
//! - Total internal reflection sends the transmitted weight along the
//!   mirror ray (`optics::refract`), in the same medium.
//! - Shadow rays are hard and every surface blocks them, refracting ones
//!   included (no caustics, no coloured shadows).
//! - A secondary ray starts off the surface (`optics::offset_origin`, along
//!   the geometric normal) and its hit is lit as seen from where it came
//!   from; the primary ray's hit is lit as seen from the camera, exactly as
//!   `ray::render` lights it, so a scene without the effects is unchanged.

use glam::DVec3;

use super::optics::{offset_origin, reflect, refract, Bend};
use super::world::{Hit, World};
use super::Ray;
use crate::scene::space::{LightKind, Scene3D};
use crate::shade::model::{light_point_relative_lit, light_point_relative_seen};

/// Bounces after the primary ray when the scene does not say.
pub const DEFAULT_DEPTH: u32 = 3;
/// Most bounces a scene may ask for (`[rays] depth`): each level can
/// double the rays (a mirror ray and a refracted ray).
pub const MAX_DEPTH: u32 = 8;

/// Why a rasterizer cannot draw `scene`, if it cannot: a material in use
/// that mirrors (`kr` > 0), or refracts (`eta`) without a rasterizer
/// blend form (`transparency`) to draw instead.
pub fn raster_refusal(scene: &Scene3D) -> Option<String> {
    for o in &scene.objects {
        for m in o
            .materials
            .iter()
            .copied()
            .chain(std::iter::once(o.material))
        {
            let mat = &scene.materials[m as usize];
            if mat.kr > 0.0 {
                return Some(format!(
                    "object `{}`: its material's `kr` (a mirror) needs rays; rasterizers cannot reflect: trace it with --raster rays (GPU) or --raster cpu (the host tracer)",
                    o.name
                ));
            }
            if mat.refraction.is_some() && mat.transmission.is_none() {
                return Some(format!(
                    "object `{}`: its material's `eta` (refraction) needs rays; rasterizers cannot refract: trace it with --raster rays (GPU) or --raster cpu (the host tracer), or set `transparency` to blend instead",
                    o.name
                ));
            }
        }
    }
    None
}

/// The refracting objects a ray is inside, innermost last, with their
/// indices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Media {
    inside: Vec<(u32, f64)>,
}

impl Media {
    /// The index of the medium the ray is in (1 outside everything).
    pub fn eta(&self) -> f64 {
        self.inside.last().map_or(1.0, |m| m.1)
    }

    /// The media on the far side of `object`'s surface (eta `eta`), and the
    /// index ratio eta_from / eta_to across it.
    pub fn across(&self, object: u32, eta: f64) -> (Media, f64) {
        let from = self.eta();
        let mut next = self.clone();
        match next.inside.iter().rposition(|m| m.0 == object) {
            Some(i) => {
                next.inside.remove(i);
            }
            None => next.inside.push((object, eta)),
        }
        let to = next.eta();
        (next, from / to)
    }
}

/// A ray on its way: the ray, its parameter range, and whether it is still
/// the camera's ray (only carried on through eta-ratio-1 surfaces).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leg {
    pub ray: Ray,
    pub t_min: f64,
    pub t_max: f64,
    pub primary: bool,
}

impl Leg {
    /// A secondary ray leaving surface point `p` (geometric normal `face`)
    /// in unit direction `dir`.
    fn from_surface(p: DVec3, face: DVec3, dir: DVec3) -> Leg {
        Leg {
            ray: Ray {
                origin: offset_origin(p, face, dir),
                dir,
            },
            t_min: 0.0,
            t_max: f64::INFINITY,
            primary: false,
        }
    }
}

/// What crossing a refracting surface does to a ray.
#[derive(Clone, Debug, PartialEq)]
pub enum Crossing {
    /// Equal indices: the same ray goes on past the hit.
    Through(Leg, Media),
    /// Bent into the far medium.
    Refracted(Leg, Media),
    /// Totally reflected, staying in its medium.
    Reflected(Leg, Media),
}

impl Crossing {
    pub fn leg(&self) -> (&Leg, &Media) {
        match self {
            Crossing::Through(l, m) | Crossing::Refracted(l, m) | Crossing::Reflected(l, m) => {
                (l, m)
            }
        }
    }
}

/// The shading normal of `hit` turned to face the ray coming along `dir`
/// (the geometric normal where they disagree about the side).
fn facing(hit: &Hit, dir: DVec3) -> DVec3 {
    let n = if hit.normal.dot(dir) > 0.0 {
        -hit.normal
    } else {
        hit.normal
    };
    if n.dot(dir) < 0.0 {
        return n;
    }
    if hit.face.dot(dir) > 0.0 {
        -hit.face
    } else {
        hit.face
    }
}

/// The light of a scene along rays, by [`World`].
pub struct Tracer<'a> {
    scene: &'a Scene3D,
    world: World,
    background: DVec3,
}

impl<'a> Tracer<'a> {
    pub fn new(scene: &'a Scene3D) -> Tracer<'a> {
        let [r, g, b, _] = scene.background;
        Tracer {
            scene,
            world: World::new(scene),
            background: DVec3::new(f64::from(r), f64::from(g), f64::from(b)) / 255.0,
        }
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// The first hit along `leg`.
    pub fn hit(&self, leg: &Leg) -> Option<Hit> {
        self.world.first_hit(&leg.ray, leg.t_min, leg.t_max)
    }

    /// The primary ray's hit and colour (unclamped RGB), if it hits.
    pub fn primary(&self, ray: Ray) -> Option<(Hit, DVec3)> {
        let leg = Leg {
            ray,
            t_min: 0.0,
            t_max: 1.0,
            primary: true,
        };
        let hit = self.hit(&leg)?;
        let c = self.shade(&leg, &hit, 0, &Media::default());
        Some((hit, c))
    }

    /// The colour along `leg` at bounce `depth` in `media`.
    pub fn radiance(&self, leg: &Leg, depth: u32, media: &Media) -> DVec3 {
        match self.hit(leg) {
            Some(hit) => self.shade(leg, &hit, depth, media),
            None => self.background,
        }
    }

    /// Whether light `i` reaches surface point `p` (geometric normal
    /// `face`): a shadow ray from `p` toward it meets nothing first.
    pub fn lit(&self, i: usize, p: DVec3, face: DVec3) -> bool {
        let (dir, t_max) = match self.scene.lights[i].kind {
            LightKind::Directional { direction } => (-direction, f64::INFINITY),
            LightKind::Point { position } | LightKind::Spot { position, .. } => {
                ((position - self.scene.camera.origin) - p, 1.0)
            }
        };
        let ray = Ray {
            origin: offset_origin(p, face, dir),
            dir,
        };
        // Strictly before the light.
        self.world
            .first_hit(&ray, 0.0, t_max)
            .is_none_or(|h| h.t >= t_max)
    }

    /// The local term at `hit` (lit as seen along `leg`).
    pub fn local(&self, leg: &Leg, hit: &Hit) -> DVec3 {
        let lit = |i: usize| f64::from(u8::from(self.lit(i, hit.point, hit.face)));
        if leg.primary {
            light_point_relative_lit(
                self.scene,
                hit.point,
                hit.normal,
                hit.face,
                hit.material,
                DVec3::ONE,
                &lit,
            )
        } else {
            light_point_relative_seen(
                self.scene,
                hit.point,
                hit.normal,
                hit.face,
                hit.material,
                -leg.ray.dir,
                &lit,
            )
        }
    }

    /// The mirror ray at `hit`.
    pub fn mirror(&self, leg: &Leg, hit: &Hit) -> Leg {
        let d = leg.ray.dir.normalize();
        Leg::from_surface(hit.point, hit.face, reflect(d, facing(hit, d)))
    }

    /// What becomes of `leg` crossing `hit`'s surface (which refracts with
    /// index `eta`) from `media`.
    pub fn cross(&self, leg: &Leg, hit: &Hit, eta: f64, media: &Media) -> Crossing {
        let (beyond, ratio) = media.across(hit.object, eta);
        if ratio == 1.0 {
            let on = Leg {
                t_min: hit.t,
                ..*leg
            };
            return Crossing::Through(on, beyond);
        }
        let d = leg.ray.dir.normalize();
        match refract(d, facing(hit, d), ratio) {
            Bend::Transmitted(t) => {
                Crossing::Refracted(Leg::from_surface(hit.point, hit.face, t), beyond)
            }
            Bend::Reflected(r) => {
                Crossing::Reflected(Leg::from_surface(hit.point, hit.face, r), media.clone())
            }
        }
    }

    /// Local + Kr x mirror + Kt x refracted, to the scene's depth.
    fn shade(&self, leg: &Leg, hit: &Hit, depth: u32, media: &Media) -> DVec3 {
        let mat = &self.scene.materials[hit.material as usize];
        let mut c = self.local(leg, hit);
        if depth >= self.scene.ray_depth {
            return c;
        }
        if mat.kr > 0.0 {
            c += mat.kr * self.radiance(&self.mirror(leg, hit), depth + 1, media);
        }
        if let Some(r) = mat.refraction {
            let crossing = self.cross(leg, hit, r.eta, media);
            let (next, inside) = crossing.leg();
            c += r.kt * self.radiance(next, depth + 1, inside);
        }
        c
    }

    /// The legs a ray follows along its transmitted branch (refracted,
    /// totally reflected or passed through) from `leg`, up to `steps`
    /// surfaces: `leg` itself first. For tests of the optics in place.
    pub fn transmitted_path(&self, leg: Leg, steps: usize) -> Vec<(Leg, Option<Crossing>)> {
        let mut out = Vec::new();
        let (mut leg, mut media) = (leg, Media::default());
        for _ in 0..steps {
            let Some(hit) = self.hit(&leg) else {
                out.push((leg, None));
                break;
            };
            let Some(r) = self.scene.materials[hit.material as usize].refraction else {
                out.push((leg, None));
                break;
            };
            let crossing = self.cross(&leg, &hit, r.eta, &media);
            out.push((leg, Some(crossing.clone())));
            let (next, inside) = crossing.leg();
            leg = *next;
            media = inside.clone();
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ray::render::render;
    use crate::scene::file3d;
    use crate::scene::source::Limits;

    fn scene(body: &str) -> Scene3D {
        let text = format!(
            "width = 32\nheight = 32\nbackground = [20, 30, 60]\n\
             [camera]\ntype = \"look-at\"\nprojection = \"perspective\"\n\
             eye = [0.0, 3.0, 5.0]\ncenter = [0.0, 0.0, 0.0]\nwindow = [-1.2, -1.2, 1.2, 1.2]\n\
             near = 2.0\nfar = 20.0\n\
             [[lights]]\ntype = \"directional\"\ndirection = [-0.3, -1.0, -0.2]\nintensity = [0.8, 0.8, 0.8]\n\
             [materials.floor]\nkd = [0.7, 0.6, 0.5]\n\
             [materials.red]\nkd = [0.8, 0.1, 0.1]\nks = [0.5, 0.5, 0.5]\nns = 20\n\
             [materials.clear]\nka = [0.0, 0.0, 0.0]\nkd = [0.0, 0.0, 0.0]\nkt = 1.0\neta = 1.0\n\
             [materials.glass]\nka = [0.0, 0.0, 0.0]\nkd = [0.05, 0.05, 0.05]\nkt = 0.9\neta = 1.5\n\
             [[objects]]\nname = \"floor\"\nmaterial = \"floor\"\n\
             shape = {{ type = \"box\", size = [6.0, 0.2, 6.0] }}\ntransforms = [{{ translate = [0.0, -1.1, 0.0] }}]\n\
             [[objects]]\nname = \"ball\"\nmaterial = \"red\"\n\
             shape = {{ type = \"sphere\", radius = 0.4 }}\ntransforms = [{{ translate = [0.8, -0.6, -0.5] }}]\n\
             {body}"
        );
        file3d::parse(
            &text,
            "t.toml",
            std::path::Path::new("."),
            &Limits { max_dimension: 64 },
        )
        .unwrap_or_else(|e| panic!("{e}"))
    }

    const SLAB: &str = "[[objects]]\nname = \"slab\"\nmaterial = \"clear\"\n\
        shape = { type = \"box\", size = [1.6, 0.3, 1.6] }\ntransforms = [{ rotate_y = 25 }, { translate = [0.2, 0.2, 0.3] }]\n";

    fn differing(a: &Scene3D, b: &Scene3D) -> usize {
        let (x, y) = (render(a), render(b));
        x.image
            .pixels()
            .zip(y.image.pixels())
            .filter(|(p, q)| p != q)
            .count()
    }

    #[test]
    fn an_eta_one_surface_changes_no_pixel() {
        let base = scene("");
        // An exact slab, and the same slab as a mesh (its triangles).
        let mesh_slab = SLAB.replace(
            "shape = { type = \"box\", size",
            "mesh = { type = \"box\", size",
        );
        for slab in [SLAB.to_string(), mesh_slab] {
            let with = scene(&slab);
            assert!(render(&with).object.contains(&2), "the slab is in view");
            assert_eq!(differing(&base, &with), 0, "{slab}");
        }
        // Glass instead of eta = 1 does bend the view.
        let glass = scene(&SLAB.replace("\"clear\"", "\"glass\""));
        assert!(differing(&base, &glass) > 20);
    }

    #[test]
    fn a_glass_slab_shifts_a_ray_by_the_closed_form_and_leaves_it_parallel() {
        let (n2, d) = (1.5, 0.5);
        let s = scene(
            "[materials.g]\nkt = 1.0\neta = 1.5\n[[objects]]\nname = \"slab\"\nmaterial = \"g\"\n\
             shape = { type = \"box\", size = [40.0, 0.5, 40.0] }\ntransforms = [{ translate = [0.0, 3.0, 0.0] }]\n",
        );
        let tracer = Tracer::new(&s);
        let o = s.camera.origin;
        for deg in [0.0f64, 15.0, 40.0, 70.0, 85.0] {
            let a = deg.to_radians();
            let dir = DVec3::new(a.sin(), -a.cos(), 0.0);
            let leg = Leg {
                ray: Ray {
                    origin: DVec3::new(0.0, 4.0, 0.0) - o,
                    dir,
                },
                t_min: 0.0,
                t_max: f64::INFINITY,
                primary: false,
            };
            let path = tracer.transmitted_path(leg, 4);
            assert!(
                matches!(path[0].1, Some(Crossing::Refracted(..)))
                    && matches!(path[1].1, Some(Crossing::Refracted(..))),
                "{deg}: {path:?}"
            );
            let (inside, out) = (path[1].0, path[2].0);
            assert!((out.ray.dir - dir).length() < 1e-12, "{deg}: not parallel");
            let b = (a.sin() / n2).asin();
            let expect = d * (a - b).sin() / b.cos();
            // The distance between the entry line and the exit line.
            let shift = (out.ray.origin - leg.ray.origin).cross(dir).length();
            assert!((shift - expect).abs() < 1e-8, "{deg}: {shift} vs {expect}");
            assert!(inside.ray.dir.y < 0.0 && inside.ray.dir.is_finite());
        }
    }

    #[test]
    fn past_the_critical_angle_the_ray_reflects_inside_never_nan() {
        let s = scene(
            "[materials.g]\nkt = 1.0\neta = 1.5\n[[objects]]\nname = \"cube\"\nmaterial = \"g\"\n\
             shape = { type = \"box\", size = [2.0, 2.0, 2.0] }\ntransforms = [{ translate = [0.0, 4.0, 0.0] }]\n",
        );
        let tracer = Tracer::new(&s);
        let o = s.camera.origin;
        // Onto the top face at 80 degrees: inside at 41 degrees from the
        // vertical, so the side face x = 1 is met at 49 degrees, past the
        // critical angle asin(1 / 1.5) = 41.8.
        let a = 80f64.to_radians();
        let dir = DVec3::new(a.sin(), -a.cos(), 0.0);
        let start = DVec3::new(0.9, 5.0, 0.0);
        let t = 1.0 / a.cos();
        let leg = Leg {
            ray: Ray {
                origin: start - dir * t - o,
                dir,
            },
            t_min: 0.0,
            t_max: f64::INFINITY,
            primary: false,
        };
        let path = tracer.transmitted_path(leg, 3);
        let Some(Crossing::Reflected(r, media)) = &path[1].1 else {
            panic!("no total internal reflection: {path:?}");
        };
        let inside = path[1].0.ray.dir;
        assert!(r.ray.dir.is_finite());
        assert!((r.ray.dir - DVec3::new(-inside.x, inside.y, inside.z)).length() < 1e-12);
        assert_eq!(media.eta(), 1.5, "still inside the glass");
        assert!(tracer.radiance(&leg, 0, &Media::default()).is_finite());
    }

    #[test]
    fn grazing_rays_at_a_glass_ball_stay_finite() {
        let s = scene(
            "[[objects]]\nname = \"glass\"\nmaterial = \"glass\"\n\
             shape = { type = \"sphere\", radius = 1.0 }\ntransforms = [{ translate = [0.0, 4.0, 0.0] }]\n",
        );
        let tracer = Tracer::new(&s);
        let o = s.camera.origin;
        for eps in [1e-2, 1e-5, 1e-9, 1e-13, 0.0, -1e-13] {
            let leg = Leg {
                ray: Ray {
                    origin: DVec3::new(1.0 - eps, 4.0, 5.0) - o,
                    dir: DVec3::NEG_Z,
                },
                t_min: 0.0,
                t_max: f64::INFINITY,
                primary: false,
            };
            let c = tracer.radiance(&leg, 0, &Media::default());
            assert!(c.is_finite(), "{eps}: {c}");
            for (l, _) in tracer.transmitted_path(leg, 8) {
                assert!(l.ray.dir.is_finite() && l.ray.origin.is_finite(), "{eps}");
            }
        }
    }

    #[test]
    fn a_ball_in_a_ball_of_the_same_glass_is_invisible_and_an_air_bubble_is_not() {
        let outer = "[rays]\ndepth = 8\n[[objects]]\nname = \"outer\"\nmaterial = \"glass\"\n\
             shape = { type = \"sphere\", radius = 0.9 }\ntransforms = [{ translate = [-0.3, 0.0, 0.4] }]\n";
        let inner = |eta: &str| {
            format!(
                "{outer}[materials.inner]\nka = [0.0, 0.0, 0.0]\nkd = [0.0, 0.0, 0.0]\nkt = 1.0\neta = {eta}\n\
                 [[objects]]\nname = \"inner\"\nmaterial = \"inner\"\n\
                 shape = {{ type = \"sphere\", radius = 0.45 }}\ntransforms = [{{ translate = [-0.2, 0.1, 0.5] }}]\n"
            )
        };
        let alone = scene(outer);
        assert_eq!(differing(&alone, &scene(&inner("1.5"))), 0);
        // Air inside glass: the index ratio is 1.5 each way, it bends.
        assert!(differing(&alone, &scene(&inner("1.0"))) > 10);
        // Media by entering and leaving.
        let (m, r) = Media::default().across(3, 1.5);
        assert_eq!((m.eta(), r), (1.5, 1.0 / 1.5));
        let (m2, r2) = m.across(4, 1.5);
        assert_eq!((m2.eta(), r2), (1.5, 1.0));
        let (m3, r3) = m2.across(3, 1.5);
        assert_eq!((m3.eta(), r3), (1.5, 1.0));
        assert_eq!(m3.across(4, 1.5), (Media::default(), 1.5));
    }

    #[test]
    fn shadow_rays_darken_the_floor_under_a_ball_to_its_ambient() {
        let lit = scene("");
        let shadowed = {
            let mut s = lit.clone();
            s.lights[0].shadow = Some(crate::scene::space::Shadow {
                map: 256,
                bias: 1.0,
                slope_bias: 1.0,
                pcf: 1,
            });
            s
        };
        let tracer = Tracer::new(&shadowed);
        let o = shadowed.camera.origin;
        // Under the ball along the light, and far from it.
        let ball = DVec3::new(0.8, -0.6, -0.5);
        let l = DVec3::new(-0.3, -1.0, -0.2).normalize();
        let under = ball + l * (0.6 / -l.y) - o - DVec3::new(0.0, 1e-12, 0.0);
        assert!(!tracer.lit(0, under, DVec3::Y));
        assert!(tracer.lit(0, DVec3::new(-2.5, -1.0, 2.5) - o, DVec3::Y));
        let (a, b) = (render(&lit), render(&shadowed));
        let darker = a
            .image
            .pixels()
            .zip(b.image.pixels())
            .filter(|(p, q)| p != q)
            .inspect(|(p, q)| assert!(q.0[0] < p.0[0], "{p:?} {q:?}"))
            .count();
        assert!(darker > 0, "{darker}");
    }

    #[test]
    fn a_mirror_shows_what_is_behind_the_camera() {
        // A black mirror facing the camera, a ball behind the camera.
        let body = "[materials.mirror]\nka = [0.0, 0.0, 0.0]\nkd = [0.0, 0.0, 0.0]\nkr = 1.0\n\
            [[objects]]\nname = \"mirror\"\nmaterial = \"mirror\"\n\
            shape = { type = \"box\", size = [8.0, 8.0, 0.1] }\n\
            transforms = [{ rotate_x = -31 }, { translate = [0.0, 0.0, -1.5] }]\n";
        let behind = "[materials.glow]\nka = [1.0, 0.0, 0.0]\nkd = [0.0, 0.0, 0.0]\n\
            [[objects]]\nname = \"behind\"\nmaterial = \"glow\"\n\
            shape = { type = \"sphere\", radius = 2.0 }\ntransforms = [{ translate = [0.0, 6.0, 10.0] }]\n";
        let empty = render(&scene(body));
        let seen = render(&scene(&format!("{body}{behind}")));
        // Without the ball the mirror shows the background (Kr = 1, black).
        let bg = [20, 30, 60, 255];
        let centre = (16 * 32 + 16) as usize;
        assert_eq!(empty.object[centre], 2);
        assert_eq!(empty.image.as_raw()[4 * centre..4 * centre + 4], bg);
        // Kr = 1 times the ball's ambient-only red (Ka Ia = 0.1, 0, 0).
        let p = &seen.image.as_raw()[4 * centre..4 * centre + 4];
        let red = crate::raster::cpu::mesh::quantise(DVec3::new(0.1, 0.0, 0.0));
        assert_eq!(p, red.0, "the ball in the mirror");
        assert_eq!(seen.object[centre], 2, "seen in the mirror, not directly");
    }

    #[test]
    fn rasterizers_refuse_mirrors_and_refraction_without_a_blend_form() {
        let mirror = scene(
            "[materials.m]\nkr = 0.5\n[[objects]]\nname = \"m\"\nmaterial = \"m\"\n\
            shape = { type = \"sphere\", radius = 0.2 }\n",
        );
        let why = raster_refusal(&mirror).unwrap();
        assert!(why.contains("object `m`") && why.contains("`kr`"), "{why}");
        let glass = scene(&SLAB.replace("\"clear\"", "\"glass\""));
        let why = raster_refusal(&glass).unwrap();
        assert!(
            why.contains("object `slab`") && why.contains("`eta`"),
            "{why}"
        );
        // With a blend form the rasterizers blend instead.
        let blended = scene(
            "[materials.b]\nkt = 0.5\neta = 1.5\ntransparency = \"interpolated\"\n\
             [[objects]]\nname = \"b\"\nmaterial = \"b\"\nshape = { type = \"sphere\", radius = 0.2 }\n",
        );
        assert_eq!(raster_refusal(&blended), None);
        assert_eq!(raster_refusal(&scene("")), None);
    }
}
