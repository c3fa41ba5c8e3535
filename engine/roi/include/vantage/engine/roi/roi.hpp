// Regions of interest (§2 of Leifman, Shtrom and Tal): interest per vertex from multi-scale
// distinctness, patch association and extremities.
#pragma once

#include "vantage/engine/roi/appearance.hpp"
#include "vantage/engine/roi/geodesic.hpp"
#include "vantage/engine/mesh/mesh.hpp"
#include "vantage/engine/mesh/prepare.hpp"

#include <atomic>
#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace vantage::engine {

/// The paper's parameters (ALGORITHM.md) with its values as defaults.
struct RoiOptions {
    int spinBins = 16;                 // §2.1
    float spinSmoothing = 1.f;         // bins of Gaussian smoothing per spin image (SpinImageOptions)
    // Spin-image voters: this many points per vertex, spread over the surface by area (0: the
    // vertices, §2.1). The paper counts vertices of evenly sampled scans, where that measures
    // area. A QEM working mesh is not even: it keeps few vertices on flat regions and many on
    // curved ones, so images on a flank or a back got a few scattered votes, looked unlike
    // every other vertex and came out as the most distinct regions (cow's flank, spot's back,
    // the bunny's back in `vantage roi --heatmap-field distinctness`). Votes by area put the
    // cow's head and muzzle and the bunny's ears and face on top instead.
    float spinSamplesPerVertex = 2.f;
    int diffusionLevels = 5;           // L in Eq. 1
    float diffusionSigma = 0.5f;       // σ in Eq. 1
    float geodesicWeight = 3.f;        // c in Eq. 2
    float neighbourFraction = 0.05f;   // K in Eq. 3, of the vertices
    float focusFraction = 0.2f;        // §2.3
    float associationSigma = 0.05f;    // σ in Eq. 5 and 6
    float limbRatio = 1.5f;            // V_CH / V_O, §2.2
    // Eq. 7 takes the maximum of distinctness and extremity, which only means something when
    // both span [0, 1]. Extremity does by definition (1 at a tip); Eq. 3's distinctness lies in
    // a narrow band whose place depends on the descriptor's scale (0.3–0.5 on the shared
    // scans), so extremities won every comparison. The multi-scale distinctness is therefore
    // stretched so that this fraction of the vertices lies at each end (0 at the least
    // distinct, 1 at the most); a negative value keeps Eq. 3's values.
    float distinctnessRange = 0.02f;
    size_t maxWorkingVertices = 4000;  // the finest scale; the others are F/2 and F/4
    // Interest is the surface's, not its triangulation's: on a mesh coarser than the coarsest
    // scale (fewer than maxWorkingVertices / 4 vertices: a box, a low-poly part), every edge
    // longer than this × the edge of an even triangulation with maxWorkingVertices is split
    // (refineLongEdges), so a cube's eight alike corners get alike interest and its faces are
    // sampled. Finer meshes keep their own vertices (splitting their few long edges moved the
    // first view of two shared scans off their informative views). 0: never.
    float longEdgeFactor = 2.f;
    // Spin-image bins are the median edge of each scale's mesh (§2.1) as long as the finest mesh
    // has at most this many vertices; a finer working mesh keeps the bins of this resolution
    // (median edge × sqrt(#V / this)), so more vertices sample the same features instead of
    // describing smaller ones. 0: the paper's rule at any size.
    size_t descriptorReferenceVertices = 4000;
    // Cuts (open boundary loops at least cutLength × half the box diagonal long: a mask's rim, a
    // bust's cut base) are no features: distinctness fades to 0 on them over cutFade of the
    // normalised geodesic (2σ of Eq. 5, the width a feature is drawn with). Small holes (a
    // scan's, a mask's eyes) keep theirs. cutFade 0: the paper's distinctness.
    float cutLength = 1.f;
    float cutFade = 0.1f;
    int volumeResolution = 64;         // voxels along the longest side, for V_O
    int volumeClosing = 2;             // voxels of morphological closing, for open meshes
    // Eq. 4's maximum must also hold over this normalised geodesic radius (0: the 1-ring only).
    // Two tips closer than twice the extremity width σ (Eq. 6) would make one patch, so a tip
    // must dominate 2σ around it; this keeps the extreme set independent of the sampling.
    float extremeNeighbourhood = 0.1f;
    // A tip must rise by the extremity width σ (Eq. 6) above where its region joins a higher
    // tip's: a bump less prominent than the width the extremity is drawn with is no limb.
    float extremeProminence = 0.05f;
    // What is painted (computeRoi with paint samples): interest = max(geometric interest,
    // appearanceWeight × appearance). A model painted one colour has appearance 0 everywhere,
    // so its interest is exactly the geometric one.
    AppearanceOptions appearance;
    float appearanceWeight = 1.f;
    // Checked between stages; set, the computation throws Error(Cancelled).
    const std::atomic<bool>* cancel = nullptr;
};

/// Interest and its parts on one mesh: each vector has one value per vertex, in [0, 1].
struct RoiResult {
    std::vector<float> interest, distinctness, association, extremity;
    std::vector<float> appearance;  // computeRoi with paint only (else empty)
    bool limbLike = false;
    double hullVolume = 0, objectVolume = 0;  // V_CH and V_O, both of the MDS mesh (normalised units)
    std::vector<uint32_t> extremeVertices;    // indices into the mesh the result is for; found on every model, extremity interest only when limbLike
    std::map<std::string, double> timingsMs;  // per stage
    // computeRoi only: the working mesh the values were computed on (its vertices are surface
    // vertices) with its own interest, for the stages that also work at that size (views).
    struct Working {
        TriangleMesh mesh;
        std::vector<float> interest;
    } working;
};

/// Single-scale distinctness (Eq. 2–3) of every vertex of `mesh`, given its normals and its
/// normalised geodesic matrix.
/// binScale multiplies the median edge length that is the spin-image bin size.
std::vector<float> singleScaleDistinctness(const TriangleMesh& mesh, const std::vector<Vec3f>& normals,
                                           const DistanceMatrix& geodesics, const RoiOptions&, float binScale = 1);

/// Interest on `mesh` itself (it is the working mesh): distinctness averaged over the mesh and
/// its F/2 and F/4 simplifications, association (Eq. 5), extremities (Eq. 6), Eq. 7.
RoiResult computeRoiOnMesh(const TriangleMesh& mesh, const RoiOptions& = {});

/// Interest for every vertex of the prepared surface: computed on the working mesh (at most
/// maxWorkingVertices) and carried to each surface vertex by its closest working-mesh point.
/// Unprocessable for a point cloud (no surface: cameraPriorViews instead).
RoiResult computeRoi(const Surface&, const RoiOptions& = {});
/// The same with the appearance term from `paint` (samplePaint of the surface's scene).
RoiResult computeRoi(const Surface&, const PaintSamples& paint, const RoiOptions& = {});

}  // namespace vantage::engine
