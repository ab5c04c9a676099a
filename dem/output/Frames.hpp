// Frames for viewing: VTK XML PolyData (.vtp) of one vertex per particle, inline base64
// `binary` data (no compression, no appended block), with the arrays OVITO 3 maps onto its
// spherocylinder shape (shapex = shapey = R, shapez = cylinder length L − 2R, `tensor` the
// rotation matrix, column-major, axis along local +z) and ParaView opens as they are; and the
// .pvd collection that lists them with their times.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "dem/particles/Particles.hpp"

namespace needle::dem {

// Writes the frame atomically.
void writeVtpFrame(const std::filesystem::path& file, const Particles& p, double time);

struct FrameEntry {
  double time;
  std::string file;  // relative to the .pvd
};
void writePvd(const std::filesystem::path& file, const std::vector<FrameEntry>& frames);

// Base64 of raw bytes (OpenSSL EVP_EncodeBlock), as VTK's binary inline format wants it.
std::string base64(const void* data, std::size_t bytes);

}  // namespace needle::dem
