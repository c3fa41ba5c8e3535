// Render layer: Embree scene, camera, sampler, integrator, denoise, encode (to come).
