#include "io/vtk.hpp"

#include <fmt/format.h>

#include "io/atomic_file.hpp"

namespace satdem::io {

namespace {

void append_points(std::string& out, const std::vector<Vec3>& points) {
  out += "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const Vec3& p : points) out += fmt::format("{:.9g} {:.9g} {:.9g}\n", p.x(), p.y(), p.z());
  out += "</DataArray></Points>\n";
}

void append_scalars(std::string& out, const std::vector<VtkScalarField>& fields) {
  for (const auto& f : fields) {
    out += fmt::format("<DataArray type=\"Float64\" Name=\"{}\" format=\"ascii\">\n", f.name);
    for (double v : f.values) out += fmt::format("{:.7g}\n", v);
    out += "</DataArray>\n";
  }
}

}  // namespace

void write_vtp_points(const std::filesystem::path& path, const std::vector<Vec3>& points,
                      const std::vector<VtkScalarField>& scalars,
                      const std::vector<VtkVectorField>& vectors) {
  std::string out;
  out.reserve(points.size() * 120);
  out +=
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
      "byte_order=\"LittleEndian\">\n<PolyData>\n";
  out += fmt::format("<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\">\n", points.size(),
                     points.size());
  append_points(out, points);
  out += "<PointData Scalars=\"radius\">\n";
  append_scalars(out, scalars);
  for (const auto& f : vectors) {
    out += fmt::format(
        "<DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"3\" format=\"ascii\">\n",
        f.name);
    for (const Vec3& v : f.values)
      out += fmt::format("{:.7g} {:.7g} {:.7g}\n", v.x(), v.y(), v.z());
    out += "</DataArray>\n";
  }
  out +=
      "</PointData>\n<Verts>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < points.size(); ++i) out += fmt::format("{}\n", i);
  out += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < points.size(); ++i) out += fmt::format("{}\n", i + 1);
  out += "</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  write_file_atomic(path, out);
}

void write_vtp_lines(const std::filesystem::path& path, const std::vector<Vec3>& points,
                     const std::vector<std::array<Index, 2>>& lines,
                     const std::vector<VtkScalarField>& cell_scalars) {
  std::string out;
  out.reserve(points.size() * 60 + lines.size() * 60);
  out +=
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
      "byte_order=\"LittleEndian\">\n<PolyData>\n";
  out += fmt::format("<Piece NumberOfPoints=\"{}\" NumberOfLines=\"{}\">\n", points.size(),
                     lines.size());
  append_points(out, points);
  out += "<CellData>\n";
  append_scalars(out, cell_scalars);
  out +=
      "</CellData>\n<Lines>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const auto& l : lines) out += fmt::format("{} {}\n", l[0], l[1]);
  out += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < lines.size(); ++k) out += fmt::format("{}\n", 2 * (k + 1));
  out += "</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  write_file_atomic(path, out);
}

void write_vtp_triangles(const std::filesystem::path& path, const std::vector<Vec3>& points,
                         const std::vector<std::array<Index, 3>>& triangles) {
  std::string out;
  out +=
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
      "byte_order=\"LittleEndian\">\n<PolyData>\n";
  out += fmt::format("<Piece NumberOfPoints=\"{}\" NumberOfPolys=\"{}\">\n", points.size(),
                     triangles.size());
  append_points(out, points);
  out += "<Polys>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const auto& t : triangles) out += fmt::format("{} {} {}\n", t[0], t[1], t[2]);
  out += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < triangles.size(); ++k) out += fmt::format("{}\n", 3 * (k + 1));
  out += "</DataArray>\n</Polys>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  write_file_atomic(path, out);
}

void write_pvtp(const std::filesystem::path& path, const std::vector<std::string>& pieces,
                const std::vector<VtkArrayInfo>& point_data,
                const std::vector<VtkArrayInfo>& cell_data) {
  std::string out =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PPolyData\" version=\"0.1\" "
      "byte_order=\"LittleEndian\">\n<PPolyData GhostLevel=\"0\">\n";
  const auto arrays = [&](const char* tag, const std::vector<VtkArrayInfo>& list) {
    if (list.empty()) return;
    out +=
        fmt::format("<{}{}>\n", tag, std::string(tag) == "PPointData" ? " Scalars=\"radius\"" : "");
    for (const auto& a : list)
      out += fmt::format("<PDataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\"/>\n",
                         a.name, a.components);
    out += fmt::format("</{}>\n", tag);
  };
  arrays("PPointData", point_data);
  arrays("PCellData", cell_data);
  out += "<PPoints><PDataArray type=\"Float64\" NumberOfComponents=\"3\"/></PPoints>\n";
  for (const auto& piece : pieces) out += fmt::format("<Piece Source=\"{}\"/>\n", piece);
  out += "</PPolyData>\n</VTKFile>\n";
  write_file_atomic(path, out);
}

void write_pvd(const std::filesystem::path& path,
               const std::vector<std::pair<double, std::string>>& entries) {
  std::string out =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (const auto& [t, file] : entries)
    out += fmt::format("<DataSet timestep=\"{:.9g}\" part=\"0\" file=\"{}\"/>\n", t, file);
  out += "</Collection>\n</VTKFile>\n";
  write_file_atomic(path, out);
}

}  // namespace satdem::io
