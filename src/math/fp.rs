//! Every numerical tolerance of prism, each with its unit and reason, and the robust ray
//! origin offset. No bare tolerance literal appears outside this file (DESIGN.md).

use super::Vec3;

/// Relative offset (dimensionless, times `1 + max|p_i|`) by which a secondary ray's origin
/// is pushed off the surface along the normal. f64 hit points computed by the shapes here
/// carry a relative error below about 1e-13 (quadratic roots with cancellation-free
/// formulas); 1e-9 clears that with a wide margin while staying far below any feature size
/// a scene describes.
pub const ORIGIN_OFFSET_REL: f64 = 1e-9;

/// Smallest ray parameter accepted as a hit (scene units, for unit-length directions).
/// Origins are already offset off their surface, so this only rejects `t = 0` exactly and
/// denormal noise.
pub const T_HIT_MIN: f64 = 1e-12;

/// Determinant below which a ray is treated as parallel to a triangle's or plane's plane
/// (dimensionless: |cos| between ray direction and normal times their lengths).
pub const PARALLEL_EPS: f64 = 1e-14;

/// Smallest length (scene units) accepted for a vector the user gives as a direction
/// (camera up, light direction, normals): below it the scene is rejected.
pub const MIN_VECTOR_LENGTH: f64 = 1e-12;

/// Relative rounding bound of the sphere's cheap miss test b² − |d|²(|c − o|² − r²) < 0
/// (dimensionless, times |d|²(|c − o|² + r²)): the dot products and squares each carry a
/// few ε of error relative to those magnitudes (b² ≤ |d|²|c − o|² by Cauchy–Schwarz); 16ε
/// covers them with margin, so only certain misses are rejected there.
pub const SPHERE_REJECT_REL: f64 = 16.0 * f64::EPSILON;

/// Relative agreement (dimensionless, of the squared column length) below which a linear
/// map's columns count as orthogonal and of one length, so that a sphere under it stays a
/// sphere (`scene::absorb`): rotations built from quaternions in f64 miss orthogonality by
/// a few ε, and any map farther from a similarity than this is kept as a transform (an
/// ellipsoid), exactly as before.
pub const SIMILARITY_REL: f64 = 1e-12;

/// Minimum path weight default (dimensionless): a branch whose accumulated weight falls
/// below this contributes less than half an 8-bit code value at full white, so it is cut.
pub const DEFAULT_MIN_WEIGHT: f64 = 1e-3;

/// Radiance values are clamped to this before they reach the film (scene radiance units),
/// and NaN becomes 0: a single runaway sample must never reach a pixel as NaN or infinity.
pub const MAX_SAMPLE_RADIANCE: f64 = 1e6;

/// Tolerance on `|d| = 1` (dimensionless) for unit-direction debug assertions.
pub const UNIT_EPS: f64 = 1e-9;

/// Half a unit in the fifth decimal (dimensionless refractive index): SCHOTT prints n_d to
/// five decimals (N-BK7 1.51680), so a glass's own Sellmeier coefficients reproduce the
/// printed value to this and no better.
pub const CATALOGUE_ND_ROUNDING: f64 = 5e-6;

/// Half a unit in the second decimal (dimensionless Abbe number): SCHOTT prints V_d to two
/// decimals (N-BK7 64.17), so a glass's own Sellmeier coefficients reproduce it to this.
pub const CATALOGUE_VD_ROUNDING: f64 = 5e-3;

/// Half a unit in the fourth decimal (dimensionless refractive index): the rounding of a
/// reference index quoted to four decimals (fused silica 1.4585, water 1.3330).
pub const FOUR_DECIMAL_ROUNDING: f64 = 5e-5;

/// Agreement (dimensionless refractive index) between Peter's 1923 two-term diamond fit and
/// the tabulated n_D = 2.4175: the fit's resonance wavelengths carry three decimals, and
/// 0.106 µm ± 0.0005 µm alone moves n_D by 3e-4; tabulated n_D of diamond spread over
/// 2.417–2.418.
pub const DIAMOND_ND_AGREEMENT: f64 = 1e-3;

/// Agreement (dimensionless refractive index) between the Abbe model evaluated with the
/// exact Fraunhofer lines and the closed form printed in KHR_materials_dispersion,
/// `n_d + (n_d − 1)/V_d · (523655/λ² − 1.5168)`: its constants round the lines to 0.01 nm
/// and to six and five figures, which moves n by at most 3.5e-6 for n_d ≤ 2.5, V_d ≥ 20.
pub const GLTF_CLOSED_FORM_AGREEMENT: f64 = 4e-6;

/// Relative round-off (dimensionless) allowed when a quantity is recomputed from a closed
/// form that defines it exactly (n_d and V_d of an Abbe or Cauchy model, a table's knots):
/// a handful of f64 operations, with the difference n_F − n_C (≳ 1e-3) amplifying the
/// 1.1e-16 unit round-off by at most 1e3.
pub const CLOSED_FORM_REL: f64 = 1e-12;
/// Coplanarity tolerance for polygon vertices (dimensionless: distance of a vertex from the
/// polygon's plane divided by the polygon's extent, the diagonal of its bounding box).
/// Vertices that come from a scene file carry decimal rounding of about 1e-15 relative;
/// 1e-9 accepts those while rejecting any visible warp (a warped polygon has no single
/// plane, so its inside test would depend on the projection axis).
pub const COPLANAR_EPS: f64 = 1e-9;

/// Load-time tolerance of a polyhedron's planes (dimensionless: for unit normals, a sine
/// or a cosine; times the solid's scale, max(1, |dᵢ|), for distances): two normals closer
/// to parallel than this do not meet in a vertex or an edge direction, a direction whose
/// cosine with every outward normal stays below it is open, and a vertex this far outside
/// a face (relative) still counts as on it. The 3×3 solves round to a few ulps of the
/// coordinates, far below it; the bounds are widened by twice it, so they hold the solid.
pub const POLYHEDRON_LOAD_REL: f64 = 1e-9;

/// Relative widening (dimensionless, times the radius) of the world sphere that encloses a
/// transformed object in a scene tested in order (`Scene::enclosing`): the box corners,
/// the transform and the radius each round by a few ulps, far below it, so the sphere's
/// certain misses are misses of the object.
pub const ENCLOSING_SPHERE_WIDEN_REL: f64 = 1e-9;

/// Relative widening (dimensionless, times the box's largest coordinate magnitude) of a
/// transparent object's world box when `Scene::alone` checks that nothing else reaches
/// into it: objects that touch it within rounding (a glass box standing on the floor, whose
/// bottom face and the floor plane are hit at the same t) count as reaching in, so a ray
/// inside it still finds the nearer of the two by the walk, as before.
pub const ALONE_BOX_WIDEN_REL: f64 = 1e-9;

/// Degeneracy tolerance for polygons (dimensionless: the largest `|(b − a) × (c − a)|` over
/// the vertices divided by the squared extent, i.e. the sine of the widest angle the
/// vertices span). Below it the vertices are collinear to within rounding and the polygon
/// has no usable plane.
pub const POLYGON_DEGENERATE_EPS: f64 = 1e-12;

// Cameras (`camera`).

/// Agreement (radians; dimensionless for unit lengths) of a camera's primary-ray
/// directions with their closed-form values: a handful of f64 trigonometric operations on
/// angles ≤ 2π, each within an ulp or two (≈ 1e-15); 1e-12 leaves margin for `asin` near
/// the equisolid rim and for the normalisations.
pub const CAMERA_ANGLE_EPS: f64 = 1e-12;

/// Agreement (pixels) of `Camera::project(ray(x, y))` with (x, y) for images up to about
/// 1e4 pixels: the direction's rounding (≈ 1e-15 rad) is magnified by at most the pixels
/// per radian near a 360° fisheye's rim, where the azimuth comes from the small sine of
/// θ ≈ π; 1e-9 covers that with margin and is far below any visible offset.
pub const CAMERA_ROUND_TRIP_PX: f64 = 1e-9;

/// Relative error bound (dimensionless, times `|a·b| + |c·d|`) of `a·b − c·d` evaluated in
/// plain f64: each product and the difference round once by at most 2⁻⁵³, so the error is
/// below 3·2⁻⁵³ of that sum (Shewchuk 1997, "Adaptive precision floating-point arithmetic
/// and fast robust geometric predicates", the `ccwerrboundA` argument). Doubled for margin;
/// a result larger than the bound has the exact sign, a smaller one is recomputed exactly
/// by [`diff_of_products`].
pub const DIFF_OF_PRODUCTS_ERRBOUND: f64 = 6.0 * f64::EPSILON / 2.0;

/// Outward padding of BVH node boxes (dimensionless, times `1 + max|coordinate|`): the
/// watertight triangle test decides hits on rounded, sheared vertex coordinates, so a hit
/// it accepts at an edge or vertex may lie an ulp or so outside the triangle's exact box.
/// 1e-12 relative is a thousand ulps, far below any feature size.
pub const BVH_BOX_PAD_REL: f64 = 1e-12;

/// Unit roundoff of f32 (2⁻²⁴, dimensionless), the ε of the f32 slab test's error bound.
pub const F32_EPS_HALF_ULP: f32 = f32::EPSILON / 2.0;

/// Factor (dimensionless) by which the BVH's wide f32 slab test enlarges its exit
/// distances. `(bound − o)·(1/d)` rounds three times in f32 (the difference, 1/d rounded
/// to f32, the product; the origin is rounded to the safe side per axis, so it adds
/// nothing), so the computed distance is within a factor (1 ± ε)³ of the exact one, and the
/// scaling itself rounds once more: 1 + 6ε exceeds 1/(1 − ε)⁴ (pbrt-v4 uses
/// `1 + 2·gamma(3)` in `Bounds3::IntersectP`, the same bound). A ray that touches a box
/// therefore never misses it by rounding.
pub const SLAB_F32_EXIT_SCALE: f32 = 1.0 + 6.0 * F32_EPS_HALF_ULP;

/// Factor (dimensionless) by which the same f32 slab test shrinks its (non-negative) entry
/// distances: 1 − 6ε is below 1/(1 + ε)⁴, so the computed entry never exceeds the exact one
/// and a box is never dropped as lying beyond the nearest hit when it is not.
pub const SLAB_F32_ENTRY_SCALE: f32 = 1.0 - 6.0 * F32_EPS_HALF_ULP;

/// Unit roundoff of f64 (2⁻⁵³), the ε of error analyses (half of `f64::EPSILON`).
pub const EPS_HALF_ULP: f64 = f64::EPSILON / 2.0;
// Polynomial root finding (`math::roots`) and the root-based shapes (torus, implicit).

/// Relative stopping width (dimensionless, times the magnitude of the bracket) of
/// bisection and of Newton refinement: a few ulps, i.e. full f64 precision.
pub const ROOT_REL_TOL: f64 = 4.0 * f64::EPSILON;

/// A leading coefficient whose largest contribution on the interval of interest is below
/// this fraction of the largest term there (dimensionless) is dropped before solving:
/// it is rounding noise of a degree that vanishes in exact arithmetic (a cylinder-like
/// implicit hit along its axis), and keeping it would put a spurious root near 1/ε.
pub const POLY_TRIM_REL: f64 = 1e-14;

/// |p(x)| at or below this fraction of Horner's magnitude Σ|cᵢ||x|ⁱ (dimensionless) is
/// taken as zero: a local extremum of p this small is a double root (a tangent ray),
/// and a polished root must come this close. Horner's typical error is about ε times
/// that magnitude (its worst case γ₂ₙ ≈ 2nε is rarely approached). Looser values turn
/// near-misses into hits: a ray 1e-6 beside the horn torus's singular point has its
/// extremum at |p| ≈ 3e-15 of the largest coefficient, and random quartics with a
/// complex pair 7e-7 off the axis were taken as double roots at 32ε. Tighter, an exact
/// double root may come out as two reals 1e-8 apart or, rarely, as a complex pair.
pub const POLY_ZERO_REL: f64 = 4.0 * f64::EPSILON;

/// Two suspected root pairs (or a pair and a root) closer than this × max(|x₁|, |x₂|, 1)
/// are the same (dimensionless, in a parametrisation whose roots of interest are of order
/// one): closed-form roots that polishing cannot take to a zero slide towards the same
/// extremum, which is then decided once.
pub const CLOSE_ROOTS_REL: f64 = 1e-6;

/// Pre-filter (dimensionless) for the near-double-root check of the closed forms: a
/// quadratic factor whose negative discriminant is below this fraction of α² + 4|β| (or
/// a cubic pair whose imaginary part is below this fraction of its modulus) is decided
/// on the polynomial (double, two close reals or complex); larger ones are plainly
/// complex.
pub const NEAR_DOUBLE_REL: f64 = 1e-6;

/// Laguerre: a root z is real when |Im z| ≤ this × max(|z|, scale), scale being the
/// magnitude of the interval asked for (dimensionless). Laguerre converges to a double
/// root only to about √ε ≈ 1.5e-8 relative, so its two copies may come back as a pair
/// with that imaginary part, and a tangent ray must still hit. The price: a genuine
/// complex pair this close to the axis is taken as real. Near a smooth surface that is a
/// ray missing by about (1e-7)² of the size, below rounding; but beside the horn's or the
/// spindle's singular points |F| grows only as (distance)², and rays passing within about
/// 1e-7 of them are wrongly reported as hits (the torus stress test counts them).
pub const LAGUERRE_IMAG_REL: f64 = 1e-7;

/// Laguerre: after each root is found, an imaginary part below this × |Re z|
/// (dimensionless) is set to zero before deflation (Numerical Recipes 3rd ed. §9.5
/// `zroots`, 2·EPS with EPS = 1e-14), so real polynomials deflate in real arithmetic.
pub const LAGUERRE_SNAP_REL: f64 = 2e-14;

/// Sturm sequences: a remainder coefficient below this × the magnitude of the division's
/// terms (dimensionless) is rounding noise and set to zero, so a polynomial with a
/// multiple root ends its sequence at the gcd and counts the root once (a noisy tail
/// would make the count of a double root 0 or 2 at random). Two close roots can leave a
/// remainder this small too (a pair split by 5e-5 left 3.5e-15 in the stress test), so
/// every root of the gcd is then re-decided on the polynomial itself (double, two close
/// reals, or complex).
pub const STURM_ZERO_REL: f64 = 1e-12;

/// Sturm sequences: a root y of the gcd that ends a sequence must be a root of p, i.e.
/// |p(y)| below this × Σ|cᵢ||y|ⁱ (dimensionless; a double root or a pair split by 1e-5
/// leaves about 1e-10 or less). Above it the sequence ended at a false gcd — a
/// remainder with a leading coefficient near 1e-6 of its others made the next division
/// lose the last remainder to rounding (a Cassini-oval ray, a heart ray) — its count is
/// wrong, and the roots come from p's critical points instead.
pub const STURM_GCD_ROOT_REL: f64 = 1e-6;

/// Widening (dimensionless, in the normalised ray parameter whose interval of interest is
/// about [−1, 1]) of the root interval, so a root exactly on the bounding box (a ray
/// tangent to the top of a torus) survives the rounding of the slab test.
pub const ROOT_PARAM_SLACK: f64 = 1e-9;

/// An implicit surface's gradient is degenerate (a singular point: the horn torus's
/// centre, a cone's apex) when its length is below this × the magnitude of the terms
/// that make it up (dimensionless): its direction would then be rounding noise.
pub const GRADIENT_DEGENERATE_REL: f64 = 1e-10;

/// At a singular point the torus takes its normal from the gradient this far back along
/// the ray (dimensionless, times R + r): far enough for a gradient well above
/// `GRADIENT_DEGENERATE_REL`, close enough to be the limit the ray arrives along.
pub const SINGULAR_BACKOFF_REL: f64 = 1e-6;

/// Solver stress tests: a nearest hit whose distance differs from the careful reference
/// by more than this × the shape's size (dimensionless, |Δt|·|d| / size) is a wrong
/// answer. A root pair split by rounding is only good to about √ε ≈ 1.5e-8.
pub const ROOT_CHECK_REL: f64 = 1e-7;
/// Relative size of a quadric's t² coefficient, against the sum of the magnitudes of its
/// terms, below which the ray counts as parallel to an asymptotic direction (a cone's side,
/// a paraboloid's axis) and the equation is solved as linear (dimensionless). Computing
/// that coefficient rounds by a few ulp (2.2e-16) of the same sum, so a smaller value has
/// no sign one can trust, and the far root it would give (beyond ~1e13 times the size of
/// the other coefficients) is noise.
pub const QUADRIC_LINEAR_EPS: f64 = 1e-14;

/// Slack (in units of the implicit field, which the superquadric kernels scale to be about
/// the relative distance to the surface) by which an interval enclosure must clear zero
/// before a ray segment is declared root-free. The enclosures are computed in
/// round-to-nearest through a chain of about ten operations, each off by at most an ulp
/// of a value of order 1: 1e-13 covers that 50 times over.
pub const MARCH_INTERVAL_SLACK: f64 = 1e-13;

/// Width (relative to the length of the ray's segment inside the bounds, dimensionless)
/// below which the interval march stops subdividing a cell it cannot prove root-free or
/// monotone, and decides it by samples instead. 2⁻⁵⁰ ≈ 8.9e-16 is a few ulp of the
/// segment: cells only get this small next to a feature the enclosures cannot exclude (a
/// superquadric's pinched sheet, 1e-14 thick, or a graze), and subdividing that far lets
/// the march follow such a sheet down to the resolution of a point on the ray. At most 50
/// halvings lead to any cell, each keeping O(1) live neighbours, so it stays cheap.
pub const MARCH_MIN_CELL_REL: f64 = 8.881_784_197_001_252e-16;

/// Number of cells (count) after which the march stops refining to `MARCH_MIN_CELL_REL`
/// and falls back to `MARCH_FALLBACK_CELL_REL`. Only rays lying in a surface at rounding
/// level (a near-box superellipsoid's face) get here; ordinary rays use 2 to 20 cells.
pub const MARCH_MAX_CELLS: usize = 2048;

/// Leaf width of the march (relative to the segment, dimensionless) once `MARCH_MAX_CELLS`
/// is spent: the remaining cells are still pruned by intervals, with at most 4096 leaves
/// per segment, finer than the stress test's reference grid (1024 cells).
pub const MARCH_FALLBACK_CELL_REL: f64 = 1.0 / 4096.0;

/// Field magnitude (units of the scaled implicit field, about a relative distance) below
/// which a sample in a non-monotone leaf cell of the march counts as a tangent (double
/// root) hit: a ray that touches the surface without crossing it, as the sphere reports.
pub const MARCH_TANGENT_EPS: f64 = 1e-12;

/// Iteration cap (count) for Newton's method safeguarded by bisection; bisection alone
/// halves a bracket to one ulp in at most about 60 steps from any f64 width of interest.
pub const NEWTON_MAX_ITER: usize = 100;

/// Push `p` off the surface with geometric normal `n`, to the side that `dir` leaves
/// towards, by an amount proportional to the magnitude of `p` (pbrt-v4 `OffsetRayOrigin`,
/// with a scalar bound).
#[inline]
pub fn offset_origin(p: Vec3, n: Vec3, dir: Vec3) -> Vec3 {
    let scale = ORIGIN_OFFSET_REL * (1.0 + p.abs().max_element());
    let off = n * scale;
    if dir.dot(n) < 0.0 {
        p - off
    } else {
        p + off
    }
}

/// [`offset_origin`] by at least `factor·p_err` as well, for hits whose point is known
/// only to within `p_err` (scene units) of the surface.
#[inline]
pub fn offset_origin_err(p: Vec3, p_err: f64, n: Vec3, dir: Vec3) -> Vec3 {
    let scale = (ORIGIN_OFFSET_REL * (1.0 + p.abs().max_element())).max(P_ERR_OFFSET_FACTOR * p_err);
    let off = n * scale;
    if dir.dot(n) < 0.0 {
        p - off
    } else {
        p + off
    }
}

/// How many times a hit's error bound `p_err` a secondary origin is pushed off
/// (dimensionless): the bound is an estimate, twice it clears the re-hit with margin.
pub const P_ERR_OFFSET_FACTOR: f64 = 2.0;

/// `a·b − c·d` with its sign exact: the plain f64 result when it is farther from zero than
/// its error bound [`DIFF_OF_PRODUCTS_ERRBOUND`], otherwise the exact value from Dekker's
/// error-free products and Shewchuk's two-two difference, rounded once. Zero is returned
/// only when `a·b = c·d` exactly. Exact barring overflow and underflow of the
/// products (|inputs| within about 1e±150).
///
/// The 2D orientation tests of the watertight triangle kernel and of the polygon inside test
/// use it, so that an edge shared by two faces is classified identically from both sides.
#[inline]
pub fn diff_of_products(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let ab = a * b;
    let cd = c * d;
    let det = ab - cd;
    if det.abs() > DIFF_OF_PRODUCTS_ERRBOUND * (ab.abs() + cd.abs()) {
        return det;
    }
    diff_of_products_exact(a, b, c, d)
}

#[cold]
fn diff_of_products_exact(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let (x1, y1) = two_product(a, b);
    let (x2, y2) = two_product(c, d);
    // (x1 + y1) − (x2 + y2) as a non-overlapping expansion e3 > e2 > e1 > e0 (Shewchuk's
    // Two_Two_Diff); the sum from the smallest up has the sign of the largest non-zero term.
    let (j, z, e0) = two_one_diff(x1, y1, y2);
    let (e3, e2, e1) = two_one_diff(j, z, x2);
    ((e0 + e1) + e2) + e3
}

/// `a + b = x + y` exactly (Knuth's Two-Sum).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    let bv = x - a;
    let av = x - bv;
    (x, (a - av) + (b - bv))
}

/// `a − b = x + y` exactly.
#[inline]
fn two_diff(a: f64, b: f64) -> (f64, f64) {
    let x = a - b;
    let bv = a - x;
    let av = x + bv;
    (x, (a - av) + (bv - b))
}

/// `(a1 + a0) − b` as the expansion `x2 + x1 + x0` (Shewchuk's Two_One_Diff).
#[inline]
fn two_one_diff(a1: f64, a0: f64, b: f64) -> (f64, f64, f64) {
    let (i, x0) = two_diff(a0, b);
    let (x2, x1) = two_sum(a1, i);
    (x2, x1, x0)
}

/// `a·b = x + y` exactly, without FMA (Dekker 1971, with Veltkamp's split).
#[inline]
fn two_product(a: f64, b: f64) -> (f64, f64) {
    let x = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    let err = x - ah * bh - al * bh - ah * bl;
    (x, al * bl - err)
}

/// `a = hi + lo` with both halves of at most 26 significant bits (Veltkamp).
#[inline]
fn split(a: f64) -> (f64, f64) {
    const SPLITTER: f64 = 134_217_729.0; // 2^27 + 1
    let c = SPLITTER * a;
    let hi = c - (c - a);
    (hi, a - hi)
}

/// A number from the user, for an error message: as Rust writes it (the shortest form that
/// reads back the same) unless that runs long, 1e16 and above or under 1e-6 in size, which
/// get an exponent (`1e300`, not 301 digits).
pub fn show(x: f64) -> String {
    let a = x.abs();
    if a.is_finite() && (a >= 1e16 || (a != 0.0 && a < 1e-6)) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// `p` as a whole number, if it is one in `[0, max]`: the test without `fract` (a libm call
/// on baseline x86-64), by a cast, which truncates (NaN to 0).
#[inline]
pub fn whole_up_to(p: f64, max: u32) -> Option<u32> {
    ((0.0..=max as f64).contains(&p) && (p as u32) as f64 == p).then_some(p as u32)
}

/// t^n by repeated squaring, inline: the products of `f64::powi` (compiler-builtins'
/// `__powidf2`, which a run-time exponent calls, behind a call) in the same order, so the
/// same bits (test in `math::num`).
#[inline]
pub fn powi_whole(t: f64, n: u32) -> f64 {
    let (mut a, mut n, mut r) = (t, n, 1.0);
    loop {
        if n & 1 != 0 {
            r *= a;
        }
        n >>= 1;
        if n == 0 {
            return r;
        }
        a *= a;
    }
}

/// `x.floor() as i64`, inline (`floor` is a libm call on baseline x86-64): the truncation,
/// one less when it rounded up. The same for every f64: NaN gives 0, and beyond the i64
/// range both saturate.
#[inline]
pub fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t.saturating_sub(((t as f64) > x) as i64)
}

/// `a` if it is greater than `b`, else `b` (so `b` when `a` is NaN): the maximum that
/// skips a NaN `a`, as one select, which vectorises where `f64::max`'s NaN rule does not.
#[inline(always)]
pub fn greater(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// Replace NaN by zero and clamp to `[0, MAX_SAMPLE_RADIANCE]`: the last guard before a
/// sample is splatted to the film. Two selects without a branch (NaN fails both
/// comparisons), so that the lanes of a spectrum are sanitised together; −0 stays −0, as
/// `f64::clamp` keeps it.
#[inline]
pub fn sanitize(x: f64) -> f64 {
    let y = if x > MAX_SAMPLE_RADIANCE { MAX_SAMPLE_RADIANCE } else { x };
    if y >= 0.0 {
        y
    } else {
        0.0
    }
}

/// Smallest superquadric / ratioquadric exponent e₁, e₂ accepted from a scene
/// (dimensionless): below it the powers 2/e of coordinate ratios near 2 overflow f64 and
/// the interval march degrades to sampling (see `shapes::superquadric`).
pub const SUPERQUADRIC_EXPONENT_MIN: f64 = 0.05;

/// Largest superquadric / ratioquadric exponent accepted from a scene (dimensionless):
/// above it the arms thin below 1e-14 of the size, finer than f64 can place a hit.
pub const SUPERQUADRIC_EXPONENT_MAX: f64 = 20.0;

/// Rounding noise of an implicit polynomial evaluated term by term (dimensionless, in
/// units of ε·Σ|term|): a sum of n terms of degree ≤ 10 rounds by at most about
/// (n + 10)·ε·Σ|term|; 64 covers the scene format's largest practical term counts.
pub const IMPLICIT_NOISE_ULPS: f64 = 64.0;

/// Cap (dimensionless, times the implicit surface's box diagonal) on the hit-point
/// uncertainty `Implicit::hit_uncertainty` reports: beyond 1e-4 of the size a secondary
/// ray would visibly skip detail, so a worse-conditioned point keeps this offset.
pub const IMPLICIT_P_ERR_MAX_REL: f64 = 1e-4;

/// Shadow feelers are not cast when the light they test could move no linear sRGB channel
/// of the pixel sample by this much even unblocked: the feeler's Phong term times the
/// branch's weight times the lane's importance (`SampledWavelengths::importance`). 1e-5
/// encodes to 0.03 of an 8-bit sRGB step even at black, so no render changes visibly,
/// while feelers for the far tail of a tight specular lobe (most feelers from glass) are
/// saved.
pub const FEELER_CUTOFF: f64 = 1e-5;

/// Half-width (dimensionless, times the implicit surface's box diagonal) of the bracket
/// in which an ill-conditioned polynomial root is moved to F's own sign change: the
/// expanded polynomial's rounding moves such roots by up to ~1e-7 of the size (measured at
/// the heart's equator: 1.3e-7), so 1e-6 holds them with margin while staying far below
/// any feature of a surface.
pub const IMPLICIT_REFINE_REL: f64 = 1e-6;

#[cfg(test)]
mod tests {
    #[test]
    fn user_numbers_are_shown_short() {
        let cases = [
            (1.5, "1.5"),
            (-0.25, "-0.25"),
            (830.0, "830"),
            (0.0, "0"),
            (1e300, "1e300"),
            (-1e-9, "-1e-9"),
            (123456789012345.0, "123456789012345"),
            (1e16, "1e16"),
            (1.25e-7, "1.25e-7"),
            (f64::INFINITY, "inf"),
            (f64::NAN, "NaN"),
        ];
        for (x, text) in cases {
            assert_eq!(show(x), text);
        }
    }

    use super::*;

    #[test]
    fn inline_floor_is_floor_for_every_kind_of_f64() {
        let mut xs = vec![0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 2.0 - 1e-16, -1e-300, 1e-300];
        xs.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY, f64::MAX, f64::MIN, 9.3e18, -9.3e18]);
        xs.extend([-9_223_372_036_854_775_808.0, 4_503_599_627_370_495.5, -4_503_599_627_370_495.5]);
        let mut x = 1e-6f64;
        while x < 1e20 {
            xs.extend([x, -x, x.next_up(), -x.next_up()]);
            x *= 1.37;
        }
        for k in -2000..2000 {
            xs.extend([k as f64, (k as f64).next_down(), (k as f64).next_up(), k as f64 * 0.37]);
        }
        for x in xs {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x:e}");
        }
    }

    #[test]
    fn whole_exponents_are_told_from_the_rest() {
        assert_eq!(whole_up_to(4.0, 16), Some(4));
        assert_eq!(whole_up_to(0.0, 16), Some(0));
        assert_eq!(whole_up_to(-0.0, 16), Some(0));
        assert_eq!(whole_up_to(16.0, 16), Some(16));
        assert_eq!(whole_up_to(4096.0, 4096), Some(4096));
        for p in [4.5, 0.125, 1.0 + f64::EPSILON, 17.0, -1.0, f64::NAN, f64::INFINITY, 1e300] {
            assert_eq!(whole_up_to(p, 16), None, "{p}");
        }
    }

    #[test]
    fn inline_whole_powers_match_powi_to_4096() {
        for n in [0u32, 1, 2, 3, 7, 20, 60, 120, 500, 1000, 4095, 4096] {
            for t in [0.0f64, 0.3, 0.999, 0.9999999, 1.0, 1.5] {
                let want = t.powi(std::hint::black_box(n as i32));
                assert_eq!(powi_whole(t, n).to_bits(), want.to_bits(), "{t}^{n}");
            }
        }
    }

    #[test]
    fn offset_goes_to_the_side_of_the_direction() {
        let p = Vec3::new(0.0, 1.0, 0.0);
        let n = Vec3::Y;
        assert!(offset_origin(p, n, Vec3::Y).y > 1.0);
        assert!(offset_origin(p, n, -Vec3::Y).y < 1.0);
        let far = Vec3::new(1e5, 0.0, 0.0);
        let d = offset_origin(far, Vec3::X, Vec3::X).x - 1e5;
        // ORIGIN_OFFSET_REL·(1 + 1e5) = 1.00001e-4, to within an ulp of 1e5 (1.46e-11).
        assert!((d - 1.00001e-4).abs() < 2e-11, "{d}");
    }

    #[test]
    fn sanitize_is_the_clamp_with_nan_to_zero_bit_for_bit() {
        let reference = |x: f64| if x.is_nan() { 0.0 } else { x.clamp(0.0, MAX_SAMPLE_RADIANCE) };
        let mut xs = vec![
            0.0,
            -0.0,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            MAX_SAMPLE_RADIANCE,
            MAX_SAMPLE_RADIANCE.next_up(),
            MAX_SAMPLE_RADIANCE.next_down(),
            f64::MAX,
            f64::MIN,
        ];
        let mut r = crate::sampling::Rng::for_pixel(3, 4);
        // Every bit pattern alike, and values around the range.
        xs.extend((0..10_000).map(|_| f64::from_bits(r.next_u64())));
        xs.extend((0..10_000).map(|_| (r.next_f64() * 4.0 - 2.0) * MAX_SAMPLE_RADIANCE));
        for x in xs {
            assert_eq!(sanitize(x).to_bits(), reference(x).to_bits(), "{x:e}");
        }
    }

    #[test]
    fn sanitize_kills_nan_and_inf() {
        assert_eq!(sanitize(f64::NAN), 0.0);
        assert_eq!(sanitize(f64::INFINITY), MAX_SAMPLE_RADIANCE);
        assert_eq!(sanitize(-1.0), 0.0);
        assert_eq!(sanitize(0.5), 0.5);
    }
    #[test]
    fn diff_of_products_sign_is_exact() {
        // 1e8+1 squared is not representable: (1e8+1)² − (1e8)·(1e8+2) = 1 exactly.
        let a = 1e8 + 1.0;
        assert_eq!(diff_of_products(a, a, 1e8, 1e8 + 2.0), 1.0);
        // Products that round to the same double but differ in truth.
        let x = 1.0 + f64::EPSILON;
        let y = 1.0 - f64::EPSILON / 2.0;
        let d = diff_of_products(x, x, x * x, 1.0);
        assert!(d > 0.0 && (d - f64::EPSILON * f64::EPSILON).abs() < 1e-40, "{d:e}");
        assert!(diff_of_products(x, y, y, x) == 0.0);
        assert!(diff_of_products(3.0, 5.0, 2.0, 7.0) == 1.0);
        // Antisymmetric bit for bit, the property shared edges rely on.
        for (a, b, c, d) in [(0.1, 0.7, 0.35, 0.2), (1e-3, 3.0, 3e-3, 1.0)] {
            assert_eq!(diff_of_products(a, b, c, d), -diff_of_products(c, d, a, b));
        }
    }
}
