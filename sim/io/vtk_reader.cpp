#include "sim/io/vtk_reader.h"

#include <tinyxml2.h>
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

namespace icedem::io {

namespace {

using tinyxml2::XMLElement;

struct Source {
  std::string path;
  std::string blob;  // the appended data after '_'
  bool compressed = false;
};

template <class T>
void append_as_double(const char* p, std::size_t bytes, std::vector<double>& out) {
  const std::size_t n = bytes / sizeof(T);
  for (std::size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, p + i * sizeof(T), sizeof(T));
    out.push_back(static_cast<double>(v));
  }
}

void convert(const std::string& type, const std::string& raw, std::vector<double>& out, const std::string& file) {
  const char* p = raw.data();
  const std::size_t b = raw.size();
  if (type == "Float64")
    append_as_double<double>(p, b, out);
  else if (type == "Float32")
    append_as_double<float>(p, b, out);
  else if (type == "Int64")
    append_as_double<std::int64_t>(p, b, out);
  else if (type == "UInt64")
    append_as_double<std::uint64_t>(p, b, out);
  else if (type == "Int32")
    append_as_double<std::int32_t>(p, b, out);
  else if (type == "UInt32")
    append_as_double<std::uint32_t>(p, b, out);
  else if (type == "Int8")
    append_as_double<std::int8_t>(p, b, out);
  else if (type == "UInt8")
    append_as_double<std::uint8_t>(p, b, out);
  else
    throw std::runtime_error(file + ": unsupported DataArray type " + type);
}

// One array's bytes from the appended block: the UInt64 block header, then zlib blocks.
std::string appended_bytes(const Source& s, std::size_t offset) {
  auto u64 = [&](std::size_t at) {
    if (at + 8 > s.blob.size()) throw std::runtime_error(s.path + ": appended data ends early (truncated file?)");
    std::uint64_t v;
    std::memcpy(&v, s.blob.data() + at, 8);
    return v;
  };
  if (!s.compressed) {
    const std::uint64_t n = u64(offset);
    if (offset + 8 + n > s.blob.size()) throw std::runtime_error(s.path + ": appended data ends early");
    return s.blob.substr(offset + 8, n);
  }
  const std::uint64_t blocks = u64(offset), block = u64(offset + 8), last = u64(offset + 16);
  if (blocks > s.blob.size()) throw std::runtime_error(s.path + ": corrupt compressed array header");
  std::size_t at = offset + 24 + 8 * blocks;
  std::string out;
  for (std::uint64_t k = 0; k < blocks; ++k) {
    const std::uint64_t csize = u64(offset + 24 + 8 * k);
    const std::uint64_t usize = (k + 1 == blocks && last != 0) ? last : block;
    if (at + csize > s.blob.size() || usize > (1ull << 34))
      throw std::runtime_error(s.path + ": corrupt compressed array");
    std::string u(usize, '\0');
    uLongf got = static_cast<uLongf>(usize);
    if (uncompress(reinterpret_cast<Bytef*>(u.data()), &got, reinterpret_cast<const Bytef*>(s.blob.data() + at),
                   static_cast<uLong>(csize)) != Z_OK ||
        got != usize)
      throw std::runtime_error(s.path + ": a compressed array does not inflate (corrupt file)");
    out += u;
    at += csize;
  }
  return out;
}

std::vector<double> values(const XMLElement* a, const Source& s) {
  std::vector<double> out;
  const std::string type = a->Attribute("type") ? a->Attribute("type") : "";
  const std::string format = a->Attribute("format") ? a->Attribute("format") : "ascii";
  if (format == "ascii") {
    std::istringstream in(a->GetText() ? a->GetText() : "");
    for (double d; in >> d;) out.push_back(d);
  } else if (format == "appended") {
    convert(type, appended_bytes(s, static_cast<std::size_t>(a->Unsigned64Attribute("offset"))), out, s.path);
  } else {
    throw std::runtime_error(s.path + ": DataArray format '" + format + "' is not read by icedem");
  }
  return out;
}

void arrays(const XMLElement* parent, const Source& s, std::map<std::string, std::vector<double>>& into,
            std::map<std::string, int>* comps) {
  for (const XMLElement* a = parent ? parent->FirstChildElement("DataArray") : nullptr; a;
       a = a->NextSiblingElement("DataArray")) {
    const char* name = a->Attribute("Name");
    if (!name) continue;
    into[name] = values(a, s);
    if (comps) (*comps)[name] = a->IntAttribute("NumberOfComponents", 1);
  }
}

}  // namespace

VtpData read_vtp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open VTK file");
  std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  Source s{path, "", false};
  std::string xml = all;
  // The raw appended block is not XML: parse the head with the block cut out.
  if (const std::size_t ad = all.find("<AppendedData"); ad != std::string::npos) {
    const std::size_t us = all.find('_', ad);
    const std::size_t end = all.rfind("</AppendedData>");
    if (us == std::string::npos || end == std::string::npos || end < us)
      throw std::runtime_error(path + ": malformed AppendedData (truncated file?)");
    std::size_t stop = end;
    while (stop > us + 1 && (all[stop - 1] == '\n' || all[stop - 1] == ' ')) --stop;
    s.blob = all.substr(us + 1, stop - us - 1);
    xml = all.substr(0, ad) + "</VTKFile>\n";
  }
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw std::runtime_error(path + ": not a VTK XML file (" + std::string(doc.ErrorStr()) + ")");
  const XMLElement* root = doc.FirstChildElement("VTKFile");
  if (!root) throw std::runtime_error(path + ": not a VTK XML file");
  if (root->Attribute("byte_order") && std::string(root->Attribute("byte_order")) != "LittleEndian")
    throw std::runtime_error(path + ": big-endian VTK data is not read by icedem");
  if (root->Attribute("header_type") && std::string(root->Attribute("header_type")) != "UInt64")
    throw std::runtime_error(path + ": VTK header_type other than UInt64 is not read by icedem");
  s.compressed = root->Attribute("compressor") != nullptr;
  const XMLElement* poly = root->FirstChildElement("PolyData");
  const XMLElement* piece = poly ? poly->FirstChildElement("Piece") : nullptr;
  if (!piece) throw std::runtime_error(path + ": no PolyData piece");
  VtpData d;
  d.points = piece->Unsigned64Attribute("NumberOfPoints");
  d.verts = piece->Unsigned64Attribute("NumberOfVerts");
  d.lines = piece->Unsigned64Attribute("NumberOfLines");
  d.polys = piece->Unsigned64Attribute("NumberOfPolys");
  arrays(poly->FirstChildElement("FieldData"), s, d.field, nullptr);
  if (const XMLElement* pts = piece->FirstChildElement("Points"); pts && pts->FirstChildElement("DataArray"))
    d.coords = values(pts->FirstChildElement("DataArray"), s);
  if (d.coords.size() != 3 * d.points)
    throw std::runtime_error(path + ": point coordinates do not match NumberOfPoints");
  arrays(piece->FirstChildElement("PointData"), s, d.point, &d.components);
  arrays(piece->FirstChildElement("CellData"), s, d.cell, &d.components);
  if (const XMLElement* lines = piece->FirstChildElement("Lines")) {
    std::map<std::string, std::vector<double>> l;
    arrays(lines, s, l, nullptr);
    d.line_connectivity = l["connectivity"];
  }
  return d;
}

std::vector<PvdEntry> read_pvd(const std::string& path) {
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS)
    throw std::runtime_error(path + ": cannot read the collection (" + std::string(doc.ErrorStr()) + ")");
  const XMLElement* root = doc.FirstChildElement("VTKFile");
  const XMLElement* col = root ? root->FirstChildElement("Collection") : nullptr;
  if (!col) throw std::runtime_error(path + ": not a VTK collection (.pvd)");
  std::vector<PvdEntry> out;
  for (const XMLElement* e = col->FirstChildElement("DataSet"); e; e = e->NextSiblingElement("DataSet")) {
    if (!e->Attribute("file")) throw std::runtime_error(path + ": a DataSet without a file");
    out.push_back({e->DoubleAttribute("timestep"), e->IntAttribute("part", 0), e->Attribute("file")});
  }
  return out;
}

}  // namespace icedem::io
