// glTF metallic-roughness BSDF: GGX (Trowbridge-Reitz) specular with Smith height-correlated
// masking and Schlick Fresnel, multiple-scattering energy compensation (Kulla and Conty 2017)
// so that rough metal keeps its energy, and a Lambert base weighted by what the specular lobe
// leaves, so that no material reflects more than it receives.
#pragma once

#include "render_math.hpp"

#include <array>
#include <optional>

namespace vantage::render {

/// Directional albedo tables of the GGX lobe over (cos θ, perceptual roughness), computed once
/// per process (shared()) by deterministic quadrature: with Schlick's Fresnel the single-scattering
/// albedo is F0·a + b.
class EnergyTables {
  public:
    static constexpr int kSize = 32;
    EnergyTables();
    /// The process's one copy, computed on first use (thread-safe): the tables are constants,
    /// and computing them took about 33 ms, which every model's renderer paid.
    static const EnergyTables& shared();
    /// Where a roughness falls between the tables' rows: a BSDF looks its roughness up several
    /// times, so it finds the rows once.
    struct Row {
        int lo = 0, hi = 0;
        float t = 0;
    };
    Row row(float roughness) const;
    /// a and b at (cosTheta, the row's roughness), bilinear.
    Vec2f singleScatter(float cosTheta, Row) const;
    /// a + b there: the F0 = 1 albedo.
    float albedo(float cosTheta, Row) const;
    /// Average over the hemisphere of a + b, cosine-weighted.
    float average(Row) const;
    /// Directions for the multiple-scattering lobe, whose shape over cos θ is (1 − E(cos θ))·cos θ
    /// (E the F0 = 1 albedo): on smooth surfaces it lies at grazing angles, where cosine
    /// sampling rarely goes. cos θ is drawn from that shape of the row nearest the roughness,
    /// piecewise constant over kMultipleBins bins (the shape changes fast at grazing angles, faster
    /// than the table's columns); the azimuth is uniform. A local direction.
    Vec3f sampleMultiple(Vec2f u, Row) const;
    /// The density per solid angle with which sampleMultiple draws a direction of this cos θ.
    float multiplePdf(float cosTheta, Row) const;

    /// The perceptual roughness of a row: 0 to 1 with both ends on rows, so that roughness 1
    /// (glTF's default) is a row's own value, not the clamped 0.98 of a grid of cell centres,
    /// which lost 1.5 % of a white rough metal's energy.
    static float rowRoughness(int row);

  private:
    /// Column position of cosTheta: the lower column and the fraction towards the next.
    static int column(float cosTheta, float& t);
    std::array<Vec2f, kSize * kSize> ab_{};
    std::array<float, kSize * kSize> albedo_{};  // a + b
    std::array<float, kSize> average_{};
    static constexpr int kMultipleBins = 128;
    std::array<float, kSize*(kMultipleBins + 1)> multipleCdf_{};  // per row: over the bins, from 0 to 1
    static int nearest(Row r) { return r.t < 0.5f ? r.lo : r.hi; }
};

struct Material {
    Vec3f baseColor{1, 1, 1};
    float metallic = 0, roughness = 1;
    bool operator==(const Material&) const = default;
};

/// What a BSDF takes from its material alone, whatever the directions.
struct MaterialTerms {
    MaterialTerms(const Material&, const EnergyTables&);
    Material material;  // the material they are of
    float alpha;        // GGX width
    EnergyTables::Row row;
    Vec3f f0;
    Vec3f msScale;       // Kulla-Conty lobe scale, per channel
    Vec3f diffuseColor;  // base colour × (1 − metallic)
    float eAvg;          // the F0 = 1 albedo averaged over the hemisphere
};

/// The last material's terms: a path meets the same material at vertex after vertex (one
/// per thread: it is not shared). Computing them was a third of a BSDF's construction.
class MaterialCache {
  public:
    const MaterialTerms& terms(const Material& m, const EnergyTables& tables) {
        if (!last_ || !(last_->material == m)) last_.emplace(m, tables);
        return *last_;
    }

  private:
    std::optional<MaterialTerms> last_;
};

/// The BSDF at one shading point for one outgoing direction `wo` (towards the viewer).
class Bsdf {
  public:
    Bsdf(const MaterialTerms&, const Frame& shading, Vec3f wo, const EnergyTables&);

    /// f · |cos θi| for the incoming direction wi (world).
    Vec3f eval(Vec3f wi) const;
    /// Solid-angle density with which sample() picks wi.
    float pdf(Vec3f wi) const;
    /// eval(wi) and pdf(wi) at once (they share the half vector and the distribution).
    Vec3f evalWithPdf(Vec3f wi, float& pdf) const;

    struct Sample {
        Vec3f wi, weight;  // weight = f · cos / pdf
        float pdf = 0;
        bool valid = false;
    };
    Sample sample(Vec2f u, float uLobe) const;

    /// Hemispherical reflectance towards wo: the denoiser's albedo guide.
    Vec3f albedo() const { return diffuseAlbedo_ + specularAlbedo_; }

  private:
    /// The half-vector terms shared by the specular value and its density.
    struct Half {
        Vec3f h;
        float d;
    };
    Half half(Vec3f wiLocal) const;
    Vec3f specular(Vec3f wiLocal, const Half&) const;
    float specularPdf(const Half&) const;

    Frame frame_;
    Vec3f wo_;  // local
    float alpha_;
    Vec3f f0_, diffuse_;         // diffuse_ = diffuse colour × (1 − specular albedo(wo)) / π
    Vec3f msScale_;              // Kulla-Conty lobe scale, per channel
    float msNorm_;               // (1 − E(wo)) / (π (1 − E averaged)), E the F0 = 1 albedo
    float lambdaO_;              // Smith Λ(wo)
    const EnergyTables& tables_;
    EnergyTables::Row row_;  // the roughness's rows in the tables
    Vec3f diffuseAlbedo_, specularAlbedo_;
    // The lobes' chances of being sampled: single scattering by visible normals, the diffuse
    // base by cosine, multiple scattering by its table; they add up to 1.
    float singleChance_, diffuseChance_, multipleChance_;
    float mixturePdf(const Half&, float cosThetaI) const;
};

}  // namespace vantage::render
