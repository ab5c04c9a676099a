// Triangle meshes from STL files, ASCII or binary (told apart by the binary size rule
// 84 + 50·n bytes), with errors that name the file and the place.
#pragma once
#include <array>
#include <filesystem>
#include <vector>

#include "dem/math/Vec3.hpp"

namespace needle::dem {

using Triangle = std::array<Vec3, 3>;

std::vector<Triangle> readStl(const std::filesystem::path& file);
void writeStlAscii(const std::filesystem::path& file, const std::vector<Triangle>& triangles);  // for tests and scenes

}  // namespace needle::dem
