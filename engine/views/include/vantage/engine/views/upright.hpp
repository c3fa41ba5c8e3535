// Which way is up: the model as it would stand on a table or a shelf. The format's convention is
// the prior (ALGORITHM.md: glTF +Y, never overturned; 3MF and STL +Z; OBJ, PLY, OFF +Y) and the
// geometry may overturn it only when the convention cannot be how the model stands and another
// up clearly can (UPRIGHT.md: a wrong flip of a correct file is worse than no flip).
//
// The evidence, as a geometer would state it:
//   - a model rests on a face of its convex hull, with its centre of mass above the support
//     polygon (the stability margin: how far inside it the centre projects);
//   - a bilaterally symmetric model stands with its symmetry plane vertical;
//   - files are mostly axis-aligned: when the file is, up is one of its six axes;
//   - an open mesh cut flat by a plane (a bust, a cut neck) stands on its cut;
//   - a figure with limbs stands on its feet: the up that puts the most limb tips on the ground;
//   - a model is shown standing up, not knocked over: of two steady poses, the taller (on the
//     shared models and 31 others, bench_upright: figures, busts and animals stood up that the
//     stability margin alone laid on their backs); a part with broad flat faces is set down on
//     one instead (a plate is not stood on edge);
//   - a photographer's band of views (10–50° above the horizon) sees the model's interest.
#pragma once

#include "vantage/engine/core/math.hpp"
#include "vantage/engine/core/scene.hpp"
#include "vantage/engine/mesh/mesh.hpp"
#include "vantage/engine/roi/extremity.hpp"
#include "vantage/engine/views/symmetry.hpp"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace vantage::engine {

enum class UpSource { Format, Estimated, Request };

/// "format", "estimated" or "request".
const char* upSourceName(UpSource);

struct UprightOptions {
    float supportTolerance = 0.02f;  // × radius: hull points this close to the lowest plane carry the model
    float facetMergeDeg = 8.f;       // hull facets whose normals are this close are one resting face
    float minFacetShare = 0.01f;     // a resting face holds at least this share of the hull's area
    int maxFacetCandidates = 24;     // the largest resting faces, besides the file axes (and any smaller face the model stands on)
    float axisFacetShare = 0.02f;    // hull area on facets within 1° of a file axis that makes the file axis-aligned
    float symmetryAngleDeg = 10.f;   // up lies in a symmetry plane to within this
    float bandMinDeg = 10.f, bandMaxDeg = 50.f;  // the photographer's band
    float marginScale = 0.1f;        // × radius: each this much margin adds what the band sees once more to the score (a cap at 1 cost bench_upright 20 axis-aligned and 52 random estimates)
    // A model whose centre of mass projects far outside the lowest points along the file's up
    // rocks onto the hull face below its centre (a file whose wheels or feet are not level):
    // when that face is within this tilt of the up and holds the centre, it does not topple.
    float maxTiltDeg = 15.f;
    // A convention whose centre of mass projects this far (× radius) outside its support (and
    // that no hull face below holds) would topple at once: it cannot be how the model stands,
    // so the best valid candidate replaces it at any confidence. A pose may carry its centre
    // somewhat beyond its feet (a rearing animal, a raised foot, a cut neck: the shared
    // elephant leans 0.27 R), so only well beyond.
    float toppleMargin = 0.3f;
    // A cut base (UPRIGHT.md: "a planar open boundary loop is a strong this-side-down signal"):
    // an open boundary loop that is planar (its points within cutPlanarity × its radius of their
    // plane), wide (radius ≥ cutMinRadius × R: not a scan's hole), with the whole model on one
    // side of its plane (to within cutSide × R), the centre of mass higher above it than the
    // loop's radius (cutRise: a bowl's or a mask's rim is not), the model overhanging it
    // (loop radius ≤ cutOverhang × the model's radius about the loop's axis: a cup's rim is the
    // model's widest), and no flat foot opposite as large as the opening (surface lying in the
    // highest plane, within supportTolerance: a vase's mouth is above its foot). The model
    // stands on that cut whatever the confidence;
    // its centre may project just outside the cut (a neck leaning forward). 0: no cut rule.
    float cutPlanarity = 0.2f;
    float cutMinRadius = 0.2f;
    float cutSide = 0.05f;
    float cutRise = 1.f;
    float cutOverhang = 0.6f;
    // A figure stands on its feet: the model's tips (the regions of interest's extreme vertices,
    // limb-like or not) within footTolerance × R of the ground are its feet on the ground, and
    // each, up to feetCounted, adds 1 / feetCounted to a candidate's score (a horse on its four
    // hooves, a figure on its two feet, not on its back). The valid candidate that puts at least
    // minFeet on the ground, more than any other candidate does, stands on its feet (three is the
    // fewest that stand): it overturns a convention that does not stand (its centre of mass
    // beyond its lowest points: a horse lying unsteadily on its side) and lies more than
    // footPoseDeg from the stance, whatever the confidence. Nearer, a convention that does not
    // topple is the stance posed, at any confidence: rearing, a foot raised (the shared elephant
    // rears 31° back from where its three feet and its trunk would touch the ground).
    float footTolerance = 0.05f;
    int feetCounted = 4;
    int minFeet = 3;
    float footPoseDeg = 45.f;
    // A file's up that stands is still overturned (at minConfidence) when the photographer's band
    // sees under this share of what the best view sees from anywhere, and the best candidate's
    // band sees at least this share and it does not stand on a rim: its interest faces the floor.
    // Half, as the camera prior's priorEscape.
    float floorBand = 0.5f;
    // A file's up that stands is also overturned (at minConfidence) when the best candidate's
    // score leads the file's up by this share of the best's, twice the file's up at 0.5: it
    // stands, but another way stands far better (a penguin stored on its head). 1: never; a part
    // with broad flat faces (UprightInput::flatFaced) never is, since it stands many ways.
    float standingLead = 0.5f;
    // Within this of the file's down, the best candidate's confidence is also measured against
    // the file's own up (its score as it would stand): a file is seldom stored upside down.
    float upsideDownDeg = 25.f;
    float minConfidence = 0.25f;     // below it the convention stands (bench_upright: no unrotated file flipped at ≥ 0.2; the most right at 0.25)
};

/// A format's up convention (ALGORITHM.md) and whether the geometry may overturn it.
struct UpConvention {
    Vec3f up{0, 1, 0};
    bool mayOverturn = true;
};
UpConvention formatUpConvention(ModelFormat);

/// A request's `up`: "auto" (nullopt) or an axis "x", "-x", "+x", "y", …; throws InvalidInput
/// naming the accepted values otherwise.
std::optional<Vec3f> parseUpAxis(const std::string&);

/// One up considered, with its evidence.
struct UpCandidate {
    Vec3f up;
    float margin = 0;        // stability margin / radius: > 0 when the centre projects inside the support
    bool rocks = false;      // margin ≤ 0, but the hull face below the centre holds it, within maxTiltDeg
    float standingMargin = 0;  // on that face when it rocks and stands there steadier than any candidate on its lowest points; else `margin`
    bool topples = false;    // the convention's: margin < −toppleMargin and it does not rock
    float tiltDeg = 0;       // when margin ≤ 0: to the hull face below the centre
    Vec3f restsOn;           // that face's inward normal when it rocks (the up it ends with); else `up`
    bool symmetric = false;  // lies in one of the symmetry planes (true when there are none)
    bool cut = false;        // stands on a cut base (UprightOptions::cutPlanarity)
    bool onRim = false;      // its lowest points are mostly on the open boundary (a vessel's mouth)
    int feet = 0;            // limb tips on the ground (UprightOptions::footTolerance)
    bool onFeet = false;     // puts the most limb tips on the ground, at least minFeet
    float band = 0;          // best Eq. 8 score from the photographer's band / the best from anywhere
    float height = 0;        // the model's extent along `up` / radius (the score grows with it)
    float score = 0;         // what ranks the valid candidates
    bool valid() const { return (standingMargin > 0 || cut) && symmetric; }
};

struct UpEstimate {
    Vec3f up;                 // the up used
    UpSource source = UpSource::Format;
    float confidence = 0;     // (best − runner-up) / best among the valid candidates; 0 for a request
    Vec3f runnerUp;           // the next candidate that is not the best's mirror image under a symmetry plane (= up when there is none)
    bool axisAligned = false; // the file's axes were the candidates
    std::vector<UpCandidate> candidates;  // best first
};

/// What the estimate looks at, all in the model's world space. `directions` are unit view
/// directions around the model and `scores` their Eq. 8 scores (Σ I·w), one per direction.
struct UprightInput {
    const TriangleMesh& mesh;  // the full surface (its hull and centre of mass)
    float radius;              // the tight bounding radius
    const std::vector<SymmetryPlane>& planes;
    const std::vector<Vec3f>& directions;
    const std::vector<double>& scores;
    // The tips of a limb-like model's limbs (the regions of interest's extreme vertices), world
    // space; empty when it has none.
    const std::vector<Vec3f>* limbTips = nullptr;
    // The model has a broad flat face (views.hpp's broadFlatFaces): a part, which is set down on
    // a face as a machinist would, so its height does not count (a plate is not stood on edge).
    bool flatFaced = false;
};

/// The candidate ups with their evidence, best first: the six file axes when the file is
/// axis-aligned, else the resting faces of the hull (and the convention, always).
std::vector<UpCandidate> upCandidates(const UprightInput&, Vec3f convention, const UprightOptions& = {},
                                      bool* axisAligned = nullptr);

/// The up to use: `convention` unless `mayOverturn` and the convention is not a valid way to
/// stand while the best candidate is, with a confidence of at least options.minConfidence (or
/// any, when the convention would topple).
/// estimateUp's rule: whether `candidates` (best first) overturn `convention` at this
/// confidence (options.minConfidence is the threshold; benches sweep it).
bool overturnsConvention(const std::vector<UpCandidate>& candidates, Vec3f convention, float confidence,
                         const UprightOptions& = {});

UpEstimate estimateUp(const UprightInput&, Vec3f convention, bool mayOverturn, const UprightOptions& = {});

/// The up a cut base gives (UprightOptions::cutPlanarity): from the cut towards the centre of
/// mass, or nullopt when no boundary loop is one.
std::optional<Vec3f> cutBaseUp(const TriangleMesh& mesh, Vec3f centreOfMass, float radius, const UprightOptions& = {});

/// Stability margin of `mesh` resting on its hull with `up` up, / radius (negative outside): the
/// support is the hull points within supportTolerance × radius of the lowest plane along `up`.
float stabilityMargin(const std::vector<Vec3f>& hullPoints, Vec3f centreOfMass, Vec3f up, float radius,
                      float supportTolerance);

/// The hull face a model set down with `up` up rocks onto: the facet by which the vertical
/// through its centre of mass leaves the hull. Its stability margin (on that face, / radius) and
/// the angle between `up` and the face's inward normal.
struct Resting {
    float margin = -INFINITY;
    float tiltDeg = 180;
    Vec3f normal;  // the face's inward normal: the up the model ends with
};
Resting restingFace(const Hull& hull, const std::vector<Vec3f>& hullPoints, Vec3f centreOfMass, Vec3f up,
                    float radius, float supportTolerance);

}  // namespace vantage::engine
