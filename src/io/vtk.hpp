// VTK XML PolyData (.vtp) files that ParaView opens, and the .pvd collection that strings them
// into a time series. Written as ASCII through the atomic writer.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/types.hpp"

namespace satdem::io {

struct VtkScalarField {
  std::string name;
  std::vector<double> values;
};
struct VtkVectorField {
  std::string name;
  std::vector<Vec3> values;
};

/// Points with point data (spheres: use a Glyph filter scaled by "radius" in ParaView).
void write_vtp_points(const std::filesystem::path& path, const std::vector<Vec3>& points,
                      const std::vector<VtkScalarField>& scalars,
                      const std::vector<VtkVectorField>& vectors);

/// Line segments between points, with one value per line (cell data).
void write_vtp_lines(const std::filesystem::path& path, const std::vector<Vec3>& points,
                     const std::vector<std::array<Index, 2>>& lines,
                     const std::vector<VtkScalarField>& cell_scalars);

/// A triangulated surface (the impact test's projectile).
void write_vtp_triangles(const std::filesystem::path& path, const std::vector<Vec3>& points,
                         const std::vector<std::array<Index, 3>>& triangles);

/// One data array's declaration in a parallel file: its name and its component count.
struct VtkArrayInfo {
  std::string name;
  int components = 1;
};

/// A parallel PolyData file (.pvtp) that ParaView opens as one data set made of `pieces` (.vtp
/// files relative to it, written by the ranks of a decomposed run), with the point data (spheres)
/// or cell data (links) arrays each piece holds, in the pieces' order.
void write_pvtp(const std::filesystem::path& path, const std::vector<std::string>& pieces,
                const std::vector<VtkArrayInfo>& point_data,
                const std::vector<VtkArrayInfo>& cell_data);

/// A ParaView collection: (time, file relative to the .pvd) pairs.
void write_pvd(const std::filesystem::path& path,
               const std::vector<std::pair<double, std::string>>& entries);

}  // namespace satdem::io
