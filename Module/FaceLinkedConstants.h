// FaceLinkedConstants.h: the named constants of the walk and the optics,
// in one place for the C++ core and the shaders. vtkFaceLinkedVolumeMapper
// hands each of them to the GLSL as a #define of the same name, so the two
// cannot drift (FACELINKED_SHADER_CONSTANTS below lists them).
#ifndef FaceLinkedConstants_h
#define FaceLinkedConstants_h

namespace facelinked
{

/// Samples per cell segment at most, for sampled integration and mean value
/// interpolation: a very small SampleDistance is capped per segment to this
/// many steps, on the GPU and the CPU alike (a warning says so), so that a
/// step of 1e-7 of the diagonal cannot run for hours.
inline constexpr int MaxSamplesPerSegment = 512;

} // namespace facelinked

#endif
