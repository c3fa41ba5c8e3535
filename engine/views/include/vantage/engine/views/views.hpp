// Viewpoint selection (§4 of Leifman, Shtrom and Tal): the few views that together show the
// regions of interest best.
#pragma once

#include "vantage/engine/core/math.hpp"
#include "vantage/engine/mesh/mesh.hpp"
#include "vantage/engine/views/symmetry.hpp"
#include "vantage/engine/views/upright.hpp"

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vantage::engine {

struct Surface;
struct RoiResult;

/// The paper's parameters (ALGORITHM.md) with its values as defaults, plus the product's
/// defaults where it is silent (up axis, front, elevation range).
struct ViewOptions {
    int candidates = 200;               // §4: points uniform on the sphere
    float distanceFactor = 2.f;         // candidate sphere radius / tight bounding radius
    float coverageStop = 0.6f;          // stop when the views cover this share of Σ I
    float gainStop = 0.1f;              // stop when the best new view adds at most this share
    int maxViews = 4;
    bool refine = true;                 // §4 stage 4
    float refineStepDeg = 3.f;          // sampling of the refinement neighbourhood
    Vec3f up{0, 1, 0};                  // glTF's +Y; OBJ by default too; the format's convention
    bool estimateUp = false;            // the geometry may overturn `up` when confident (upright.hpp)
    bool upFromRequest = false;         // `up` was asked for (reported as its source)
    UprightOptions upright;
    Vec3f front{0, 0, 1};               // glTF's +Z: azimuth 0
    float minElevationDeg = -10.f;      // no thumbnails from underneath unless opened to −90
    float maxElevationDeg = 90.f;
    float visibilityOffset = 1e-3f;     // ray origin offset along the normal, × bounding radius
    // The camera prior (ALGORITHM.md): a product photographer's first shot comes from above the
    // horizon, from the front or three-quarter front. The first view is the best one within
    // the band (and within the cone around the front, when the model has one), unless what it
    // sees there falls below `priorEscape` of what the best view anywhere sees (a bowl's
    // inside, a coin lying flat): then the cone is dropped first, then the band. Later views
    // go anywhere above the floor. Off, the selection is the paper's.
    bool cameraPrior = true;
    float priorMinElevationDeg = 10.f;
    float priorMaxElevationDeg = 50.f;
    float priorFrontConeDeg = 45.f;     // azimuth from the front: a three-quarter view
    // Beyond the three-quarter view a photographer turns on towards the profile only for what
    // it shows: there the first view's score is scaled by 1 − priorProfilePull · ((a − cone) /
    // (90° − cone))², so that at the profile (a = 90°) it must see 1 / (1 − pull) of what the
    // three-quarter view sees (twice at 0.5, the share at which the prior gives way: a teapot's
    // profile, showing spout and handle, not its spout with the handle behind the pot). The
    // back half (a > 90°) is not the front's: it is left to the rules after the front's.
    float priorProfilePull = 0.5f;
    // Within the band the first view leans to the photographer's usual height: its score is
    // scaled by 1 − priorElevationPull · ((e − preferred) / 25°)², 0.8 at 50°, 0.93 at 10°.
    float priorPreferredElevationDeg = 25.f;
    float priorElevationPull = 0.2f;
    float priorEscape = 0.5f;
    // The three-quarter turn: a broad flat face seen square-on reads as a flat outline (a box's
    // side as a rectangle, a panel standing on edge as a sheet), so a photographer turns the
    // object until its form shows. The first view keeps at least priorSquareOnDeg between its
    // direction and the normal (either side) of every broad flat face: a plane direction that
    // holds priorFlatFaceShare of the surface area (broadFlatFaces). It gives way like the cone
    // and the band (priorEscape). Curved and organic surfaces have no broad flat face.
    float priorSquareOnDeg = 30.f;
    float priorFlatFaceShare = 0.1f;
    // No view, first or later, grazes a plate: a flat face direction holding at least
    // plateShare of the surface (most of it: a plate, a sheet, a panel) is never seen within
    // plateGrazingDeg of edge-on, where it shrinks to its rim. With the camera prior only.
    float plateShare = 0.5f;
    float plateGrazingDeg = 15.f;
    // A flat picture: a plate with no depth (the model's extent along the plate's normal is at
    // most pictureDepth × radius: a drawing, an outline cut from a sheet, a 2D mesh). The
    // three-quarter turn shows a box's form; a picture has none beyond its face, and turned it
    // only shrinks. Its first view is within pictureSquareOnDeg of square-on, from either side
    // and not from below the horizon, whatever the band: a picture standing is shot straight on,
    // one lying flat from above. The elevation limits still hold: where they rule square-on out,
    // the first view is within pictureSquareOnDeg of the nearest direction they allow. With the
    // camera prior only.
    float pictureDepth = 0.02f;
    float pictureSquareOnDeg = 10.f;
    // An uncertain up hedges the first view. When the up was estimated with a confidence below
    // upright.minConfidence (the threshold below which a file's own up stands), the runner-up
    // is nearly as likely, so the first view is also kept above the runner-up's horizon: a
    // photographer unsure which way is up shoots from where the model is seen from above either
    // way. Not when the two are within hedgeOppositeDeg of opposite, where no view is above
    // both. The band's rules are tried hedged first, then as they were. With the camera prior.
    bool hedgeUncertainUp = true;
    float hedgeOppositeDeg = 10.f;
    // The front of a model with a vertical symmetry plane: the end of the plane's horizontal
    // axis the interest leans to, when its interest-weighted mean lies this far (× radius)
    // beyond the vertices' mean.
    float frontLean = 0.02f;
    // Outside, not inside (open shells: a mask, a helmet, a bust with an open base): a sample
    // seen from its inside side counts this much of what it counts seen from outside. Its
    // outside is the side from which the model's convex hull is left the sooner (from the
    // surface itself, not the file's normals); within a factor 2, both sides are.
    float insideWeight = 0.1f;
    SymmetryOptions symmetry;
};

struct View {
    Vec3f direction;       // unit, from the centre to the camera
    Vec3f position;        // centre + direction × distance
    float azimuthDeg = 0;  // around `up` from `front`, towards front × up's right-hand side (+X for glTF)
    float elevationDeg = 0;
    float score = 0;       // Σ I·w for rank 0 (Eq. 8), δ after (Eq. 9), before normalising
    float interestGain = 0;  // score / Σ I
    float candidateGain = 0;  // the same for the unrefined candidate it grew from, / Σ I
};

struct ViewResult {
    Vec3f center;
    float radius = 0;      // tight bounding radius; cameras sit at distanceFactor × radius
    Vec3f up;
    UpEstimate upEstimate;     // where `up` came from; its candidates when estimated
    bool hasFront = false;     // a front was found (symmetry plane + interest)
    Vec3f front;               // unit, horizontal: towards a viewer facing the model's front
    float frontLean = 0;       // how far (× radius) the interest leans along the vertical symmetry plane
    std::vector<Vec3f> flatFaces;  // the broad flat faces' unit normals (broadFlatFaces), broadest first
    std::optional<Vec3f> picture;  // the normal of the plate the model is, when it is a flat picture
    std::optional<Vec3f> hedgedUp;  // the runner-up up whose horizon the first view was also kept above
    std::vector<View> views;  // in rank order
    float coveredInterest = 0;  // Σ of the views' interest gains
    std::vector<SymmetryPlane> symmetryPlanes;
    std::map<std::string, double> timingsMs;
};

/// Occlusion queries against a triangle mesh (Embree). The mesh is copied into the BVH.
class Occluder {
  public:
    explicit Occluder(const TriangleMesh&);
    ~Occluder();
    Occluder(const Occluder&) = delete;
    Occluder& operator=(const Occluder&) = delete;
    /// Eq. 8's weight of each sample seen from `eye`: sqrt(|cos β|) when the segment from it
    /// (offset by `offset` along its normal, towards the eye's side) to the eye is unoccluded,
    /// else 0. Two-sided: on a closed surface the far side hides what faces away; `twoSided`
    /// false gives what faces away 0 without a ray (the same answer on a closed, oriented mesh). Samples with `mask[i] == false` (when a mask is given) get 0 without a ray.
    /// `outside` (when given) says per sample which side of it is the outside: +1 its normal's
    /// side, -1 the other, 0 both (a sheet); seen from the inside a sample's weight is
    /// multiplied by `insideWeight`.
    std::vector<float> weights(Vec3f eye, const std::vector<Vec3f>& points, const std::vector<Vec3f>& normals,
                               float offset, const std::vector<bool>* mask = nullptr, bool twoSided = true,
                               const std::vector<int8_t>* outside = nullptr, float insideWeight = 1) const;


  private:
    struct Bvh;
    std::unique_ptr<Bvh> bvh_;
};

/// Which side of each sample is the outside: +1 its normal's side, -1 the other, 0 both. The
/// side along which a ray from the sample leaves the convex hull of `points` at most half as far
/// as along the other (a shell's outside, a mask's face side, a bowl's underside).
std::vector<int8_t> outsideSides(const std::vector<Vec3f>& points, const std::vector<Vec3f>& normals);

/// The normals of the mesh's broad flat faces: directions (within about 3°, either side merged
/// as one plane direction) whose triangles hold at least `minShare` of the surface area, the
/// broadest first, each the area-weighted mean of its triangles' normals. Parallel faces (a
/// plate's two sides, a box's opposite sides) are one direction. `shares` (when given) gets each
/// one's share of the surface area.
std::vector<Vec3f> broadFlatFaces(const TriangleMesh&, float minShare, std::vector<float>* shares = nullptr);

/// `count` directions uniform on the unit sphere (Fibonacci), y along `up`.
std::vector<Vec3f> fibonacciDirections(int count, Vec3f up);

/// Sets `o`'s up from the request (`asked`, kept as asked) or else from the format's convention
/// (ALGORITHM.md), which the geometry may overturn where the format allows it.
void applyUpPolicy(ViewOptions& o, ModelFormat format, const std::optional<Vec3f>& asked);

/// Viewpoints for `samples` (the mesh whose vertices carry `interest`, e.g. the working mesh),
/// seen around `bound` with `occluder` (the full surface) hiding what it hides. `limbTips`: the
/// tips of a limb-like model's limbs, for the up estimate (UprightInput).
ViewResult selectViews(const TriangleMesh& occluder, const Sphere& bound, const TriangleMesh& samples,
                       const std::vector<float>& interest, const ViewOptions& = {},
                       const std::vector<Vec3f>& limbTips = {});

/// The model's tips (the regions of interest's extreme vertices on the surface), found on every
/// model, limb-like or not (a stocky figure's hooves), for the up estimate's feet.
std::vector<Vec3f> limbTips(const Surface&, const RoiResult&);

/// The same on a prepared surface and its regions of interest (their working mesh).
ViewResult selectViews(const Surface&, const RoiResult&, const ViewOptions& = {});

/// Views from the camera prior alone, for what has no regions of interest (a point cloud: no
/// surface to find them on). The first from the three-quarter front (priorFrontConeDeg from
/// `front`) at the photographer's preferred elevation (priorPreferredElevationDeg, within the
/// band and the floor); the second, when maxViews allows, from the opposite three-quarter back
/// at the same height, so that the two show every side. `up` is o.up as set (the convention or
/// the request: nothing to estimate it from); interest gains and covered interest are 0.
ViewResult cameraPriorViews(const Sphere& bound, const ViewOptions& = {});

}  // namespace vantage::engine
