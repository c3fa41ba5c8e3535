// The render layer (Embree scene, camera, sampler, integrator, denoiser, encoding) arrives with
// its own issue; this header marks the layer's include folder until then.
#pragma once
