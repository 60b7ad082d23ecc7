// npfield_ros1._octomap: OctoMap .bt / .ot files read and written by Debian's liboctomap.
//
// Why a binding and not a reader of our own: the octree serialisation (the 2-bit child
// codes of .bt, the per-node-type payloads of .ot, pruning, the max-likelihood
// conversion, the key <-> coordinate arithmetic) is the library's; using it keeps every
// file octomap_server, RTAB-Map or octovis writes readable exactly as they read it. No
// maintained Python package wraps OctoMap for Python 3.11 on Debian (octomap-python is a
// Cython build against a vendored copy), so the binding is the shortest route to the
// library itself.
//
// What is ours: a structural check of the node stream before the library sees it. The
// library's readers recurse on whatever bits they read, without a depth limit or an end
// of stream test, so a truncated or corrupt file is undefined behaviour in there (it
// reads garbage past the end, or recurses until the stack overflows). The check walks
// the same layout with the tree's depth limit (16), the byte count and a node budget, and
// only a stream that passes reaches the library.
//
// Arrays cross as Python buffers (the buffer protocol, bytes), not through pybind11's
// numpy.h: Debian's pybind11 2.10 predates numpy 2's dtype layout and builds 1-D arrays
// with zero strides under the venv's numpy 2.3; the buffer protocol is CPython's own.
#include <octomap/AbstractOcTree.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace py = pybind11;

namespace {

const int kTreeDepth = 16;  // octomap's fixed depth: leaves of the finest voxels are at depth 16

// The library's compiled code reports progress and errors on std::cerr; while it reads or
// writes for us that goes into a string, which becomes part of an error message.
struct CerrCapture {
  std::ostringstream text;
  std::streambuf* old;
  CerrCapture() : old(std::cerr.rdbuf(text.rdbuf())) {}
  ~CerrCapture() { std::cerr.rdbuf(old); }
  std::string why() const {
    std::string t = text.str();
    size_t at = t.rfind("ERROR");
    if (at == std::string::npos) return "";
    t = t.substr(at);
    t.erase(t.find_last_not_of("\r\n ") + 1);
    return " (" + t + ")";
  }
};

// AbstractOcTree::readHeader is protected; a derived class may call it.
struct HeaderReader : octomap::AbstractOcTree {
  static bool read(std::istream& s, std::string& id, unsigned& size, double& res) {
    return readHeader(s, id, size, res);
  }
};

struct Stream {
  const std::string& path;
  const unsigned char* p;
  size_t n, pos, start;
  uint64_t nodes, max_nodes;

  void need(size_t k) {
    if (n - pos < k)
      throw std::invalid_argument(path + ": truncated: the file ends inside node " + std::to_string(nodes) +
                                  ", " + std::to_string(pos - start) + " bytes into the tree data");
  }
  void count(int depth) {
    if (depth > kTreeDepth)
      throw std::invalid_argument(path + ": corrupt node data: a node deeper than the octree's 16 levels");
    if (++nodes > max_nodes)
      throw std::invalid_argument(path + ": more than " + std::to_string(max_nodes) + " nodes (the limit)");
  }
};

// .bt (OccupancyOcTreeBase::readBinaryNode): per inner node two bytes of 2-bit child codes
// (01 occupied leaf, 10 free leaf, 11 inner, 00 none); inner children follow in index order.
void scan_binary(Stream& s, int depth) {
  s.need(2);
  unsigned codes = s.p[s.pos] | (unsigned(s.p[s.pos + 1]) << 8);
  s.pos += 2;
  for (int i = 0; i < 8; ++i)
    if ((codes >> (2 * i)) & 3u) s.count(depth + 1);
  for (int i = 0; i < 8; ++i)
    if (((codes >> (2 * i)) & 3u) == 3u) {
      if (depth + 1 >= kTreeDepth)
        throw std::invalid_argument(s.path + ": corrupt node data: an inner node at the octree's last level");
      scan_binary(s, depth + 1);
    }
}

// .ot (OcTreeBaseImpl::readNodesRecurs): the node's payload, one byte of child bits, the
// children in index order.
void scan_full(Stream& s, int depth, size_t payload) {
  s.need(payload + 1);
  float value;
  std::memcpy(&value, s.p + s.pos, sizeof(value));
  if (!std::isfinite(value))
    throw std::invalid_argument(s.path + ": corrupt node data: a non-finite occupancy value");
  unsigned children = s.p[s.pos + payload];
  s.pos += payload + 1;
  for (int i = 0; i < 8; ++i)
    if ((children >> i) & 1u) {
      s.count(depth + 1);
      scan_full(s, depth + 1, payload);
    }
}

class Map {
 public:
  Map(std::unique_ptr<octomap::AbstractOccupancyOcTree> tree, std::string type)
      : tree_(std::move(tree)), type_(std::move(type)) {}

  static Map read(const std::string& path, uint64_t max_nodes) {
    std::ifstream f(path, std::ios::binary | std::ios::ate);
    if (!f) throw std::invalid_argument(path + ": cannot open the file");
    std::streamoff bytes = f.tellg();
    // A node takes at most 8 bytes in the formats read (a ColorOcTree .ot node): a larger file
    // holds more nodes than the limit, and is refused before it is read into memory.
    if (bytes < 0 || uint64_t(bytes) > 4096 + 8 * max_nodes)
      throw std::invalid_argument(path + ": " + std::to_string(bytes) + " bytes, more than a tree of " +
                                  std::to_string(max_nodes) + " nodes (the limit) can take");
    std::string buf(size_t(bytes), '\0');
    f.seekg(0);
    if (!f.read(&buf[0], bytes)) throw std::invalid_argument(path + ": read error");

    CerrCapture log;
    std::istringstream s(buf);
    std::string first, id;
    std::getline(s, first);
    bool binary = first.rfind("# Octomap OcTree binary file", 0) == 0;
    if (!binary && first.rfind("# Octomap OcTree file", 0) != 0)
      throw std::invalid_argument(path + ": not an OctoMap file (the first line is not '# Octomap OcTree binary file' "
                                         "or '# Octomap OcTree file')");
    unsigned size = 0;
    double res = 0.0;
    if (!HeaderReader::read(s, id, size, res) || !s)
      throw std::invalid_argument(path + ": malformed header (needs id, size, res and data lines)" + log.why());
    if (!(std::isfinite(res) && res > 0.0))
      throw std::invalid_argument(path + ": resolution " + std::to_string(res) + " is not positive");
    size_t payload = 0;
    if (!binary) {
      if (id == "OcTree") payload = sizeof(float);
      else if (id == "ColorOcTree") payload = sizeof(float) + 3;
      else throw std::invalid_argument(path + ": tree type '" + id + "' is not supported (OcTree, ColorOcTree)");
    }
    const size_t start = size_t(s.tellg());
    Stream st{path, reinterpret_cast<const unsigned char*>(buf.data()), buf.size(), start, start, 0, max_nodes};
    if (size > 0) {
      st.count(0);
      if (binary) scan_binary(st, 0);
      else scan_full(st, 0, payload);
    }
    if (st.pos != st.n)
      throw std::invalid_argument(path + ": " + std::to_string(st.n - st.pos) + " bytes after the tree data");
    if (st.nodes != size)
      throw std::invalid_argument(path + ": the header says " + std::to_string(size) + " nodes, the data holds " +
                                  std::to_string(st.nodes));

    std::istringstream data(buf);
    if (binary) {
      // The binary format is one for every occupancy tree; read as an OcTree (colours are not in it).
      auto tree = std::make_unique<octomap::OcTree>(res);
      if (!tree->readBinary(data)) throw std::invalid_argument(path + ": the OctoMap library refused the file" + log.why());
      return Map(std::move(tree), "OcTree");
    }
    std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read(data));
    auto* occ = dynamic_cast<octomap::AbstractOccupancyOcTree*>(any.get());
    if (occ == nullptr) throw std::invalid_argument(path + ": the OctoMap library refused the file" + log.why());
    any.release();
    return Map(std::unique_ptr<octomap::AbstractOccupancyOcTree>(occ), id);
  }

  // A tree from points, for tests: each point is one observation of its voxel.
  // ``color``: a ColorOcTree (what octomap_server's colour build saves), colours left white.
  static Map from_points(double res, py::buffer occupied, py::buffer free, bool color) {
    if (!(std::isfinite(res) && res > 0.0)) throw std::invalid_argument("resolution must be positive");
    if (color) return fill(std::make_unique<octomap::ColorOcTree>(res), occupied, free, "ColorOcTree");
    return fill(std::make_unique<octomap::OcTree>(res), occupied, free, "OcTree");
  }

  template <class T>
  static Map fill(std::unique_ptr<T> tree, py::buffer& occupied, py::buffer& free, const char* type) {
    for (int pass = 0; pass < 2; ++pass) {
      bool occ = pass == 1;
      py::buffer_info b = (occ ? occupied : free).request();
      if (b.size == 0) continue;
      if (b.format != py::format_descriptor<double>::format() || b.ndim != 2 || b.shape[1] != 3 ||
          b.strides[1] != sizeof(double) || b.strides[0] != 3 * sizeof(double))
        throw std::invalid_argument("points must be a C-contiguous (N, 3) float64 array");
      const double* p = static_cast<const double*>(b.ptr);
      for (py::ssize_t i = 0; i < b.shape[0]; ++i)
        if (tree->updateNode(p[3 * i], p[3 * i + 1], p[3 * i + 2], occ) == nullptr)
          throw std::invalid_argument("point " + std::to_string(i) + " lies outside the octree's range");
    }
    return Map(std::move(tree), type);
  }

  // .bt (maximum-likelihood, pruned, as octomap_server's binary maps) or .ot (full).
  void write(const std::string& path, bool binary) {
    CerrCapture log;
    bool ok = binary ? tree_->writeBinary(path) : tree_->write(path);
    if (!ok) throw std::invalid_argument(path + ": cannot write the file" + log.why());
  }

  double resolution() const { return tree_->getResolution(); }
  const std::string& type() const { return type_; }
  size_t num_nodes() const { return tree_->size(); }

  py::tuple bounds() const {
    double x0 = 0, y0 = 0, z0 = 0, x1 = 0, y1 = 0, z1 = 0;
    if (tree_->size() > 0) {
      tree_->getMetricMin(x0, y0, z0);
      tree_->getMetricMax(x1, y1, z1);
    }
    return py::make_tuple(py::make_tuple(x0, y0, z0), py::make_tuple(x1, y1, z1));
  }

  // Leaves whose vertical extent overlaps (z_min, z_max), as bytes: centres (N, 3) float64,
  // sizes (N,) float64, occupied (N,) uint8.
  py::tuple leaves(double z_min, double z_max) const {
    std::vector<double> c, size;
    std::vector<uint8_t> occ;
    visit([&](double x, double y, double z, double s, bool o) {
      c.insert(c.end(), {x, y, z});
      size.push_back(s);
      occ.push_back(o ? 1 : 0);
    }, z_min, z_max);
    auto bytes = [](const void* p, size_t n) { return py::bytes(static_cast<const char*>(p), n); };
    return py::make_tuple(bytes(c.data(), c.size() * sizeof(double)), bytes(size.data(), size.size() * sizeof(double)),
                          bytes(occ.data(), occ.size()));
  }

  // The band projected into ``out``, a C-contiguous (rows, cols) int8 grid whose cell (0, 0) has
  // its lower-left corner at (x0, y0): a cell is 100 where an occupied leaf in the band covers part
  // of it, else 0 where a free one does, else -1 (nothing observed). Done here, not in numpy: one
  // pass over the leaves writing int8 cells, where numpy would need per-size groups of leaves or
  // count arrays of 8 bytes a cell.
  void project(double z_min, double z_max, double x0, double y0, double res, py::buffer out) const {
    py::buffer_info b = out.request(true);
    if (b.format != py::format_descriptor<int8_t>::format() || b.ndim != 2 || b.strides[1] != 1 ||
        b.strides[0] != b.shape[1])
      throw std::invalid_argument("project: out must be a C-contiguous 2-D int8 array");
    if (!(res > 0.0)) throw std::invalid_argument("project: resolution must be positive");
    const py::ssize_t rows = b.shape[0], cols = b.shape[1];
    int8_t* g = static_cast<int8_t*>(b.ptr);
    std::fill(g, g + rows * cols, int8_t(-1));
    const double eps = 1e-6;  // in cells: a leaf that only touches a cell's edge does not cover it
    visit([&](double x, double y, double, double s, bool o) {
      py::ssize_t c0 = std::max<py::ssize_t>(0, py::ssize_t(std::floor((x - 0.5 * s - x0) / res + eps)));
      py::ssize_t c1 = std::min<py::ssize_t>(cols, py::ssize_t(std::ceil((x + 0.5 * s - x0) / res - eps)));
      py::ssize_t r0 = std::max<py::ssize_t>(0, py::ssize_t(std::floor((y - 0.5 * s - y0) / res + eps)));
      py::ssize_t r1 = std::min<py::ssize_t>(rows, py::ssize_t(std::ceil((y + 0.5 * s - y0) / res - eps)));
      for (py::ssize_t r = r0; r < r1; ++r)
        for (py::ssize_t c = c0; c < c1; ++c) {
          int8_t& v = g[r * cols + c];
          if (o) v = 100;
          else if (v < 0) v = 0;
        }
    }, z_min, z_max);
  }

 private:
  template <class F>
  void visit(F f, double z_min, double z_max) const {
    if (auto* t = dynamic_cast<const octomap::OcTree*>(tree_.get())) visit_tree(*t, f, z_min, z_max);
    else if (auto* t = dynamic_cast<const octomap::ColorOcTree*>(tree_.get())) visit_tree(*t, f, z_min, z_max);
    else throw std::invalid_argument("unsupported tree type " + type_);
  }

  template <class T, class F>
  static void visit_tree(const T& tree, F& f, double z_min, double z_max) {
    const double tol = 1e-9;  // m: a voxel that only touches the band's edge is not in it
    for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
      double z = it.getZ(), s = it.getSize();
      if (z - 0.5 * s < z_max - tol && z + 0.5 * s > z_min + tol)
        f(it.getX(), it.getY(), z, s, tree.isNodeOccupied(*it));
    }
  }

  std::unique_ptr<octomap::AbstractOccupancyOcTree> tree_;
  std::string type_;
};

}  // namespace

PYBIND11_MODULE(_octomap, m) {
  m.doc() = "OctoMap .bt / .ot files through liboctomap (see npfield_ros1.maps.octomap)";
  m.attr("OCTOMAP_VERSION") = NPFIELD_OCTOMAP_VERSION;  // the library it was built against (CMakeLists.txt)
  py::class_<Map>(m, "Tree")
      .def_static("read", &Map::read, py::arg("path"), py::arg("max_nodes"))
      .def_static("from_points", &Map::from_points, py::arg("resolution"), py::arg("occupied"), py::arg("free"),
                  py::arg("color") = false)
      .def("write", &Map::write, py::arg("path"), py::arg("binary"))
      .def_property_readonly("resolution", &Map::resolution)
      .def_property_readonly("type", &Map::type)
      .def_property_readonly("num_nodes", &Map::num_nodes)
      .def("bounds", &Map::bounds)
      .def("leaves", &Map::leaves, py::arg("z_min"), py::arg("z_max"))
      .def("project", &Map::project, py::arg("z_min"), py::arg("z_max"), py::arg("x0"), py::arg("y0"),
           py::arg("resolution"), py::arg("out"));
}
