// Road pavement as triangular finite elements (paper section 3). Owner: engine/road.
#pragma once
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "crashsim/terrain.h"

namespace crashsim {

struct Surface {
  std::string name;
  SurfaceFriction friction;
};
using SurfaceTable = std::vector<Surface>;  // order is stable; index = surface id

// ---- What a case says about the road (SI, radians) ----
struct RoadSection {
  enum class Kind { straight, arc } kind = Kind::straight;
  double length_m = 100.0;
  double radius_m = 0.0;  // arc only
  bool turn_left = true;  // arc only
  std::optional<double> superelevation_pct;  // arc only; + banks towards the centre; absent: road crossfall
};
struct Shoulder { double width_m = 0.0; int surface = -1; };
struct Patch { int surface = -1; std::vector<Vec2> polygon_m; };
struct Bump {
  // circular: circular-arc segment; sinusoidal: H sin^2(pi u / L) (Watts-type); flat_top: linear ramps + plateau
  enum class Profile { circular, sinusoidal, flat_top } profile = Profile::circular;
  double x_m = 0, length_m = 0.9, height_m = 0.075;  // x_m: centre of the bump along the road
  double plateau_m = 0.0;                   // flat_top only
  double y_min_m = -1e9, y_max_m = 1e9;     // cushions are narrower than the carriageway
};
struct Roughness { char iso_class = 0; unsigned seed = 1; };  // 0 = none, 'A'..'F'
struct ImportedSurface {
  std::string path;  // absolute
  double scale = 1.0;
  Mat3 axes = Mat3::Identity();  // file axes -> road axes
  Vec3 offset_m{0, 0, 0};
  std::vector<std::pair<std::string, int>> material_surfaces;  // mesh/material name -> surface id
};

struct RoadSpec {
  std::vector<RoadSection> sections;  // chained from (0,0) heading +x
  double width_m = 7.0;
  int lanes = 2;
  double node_spacing_m = 0.5;
  int surface = 0;
  Shoulder shoulders;
  double crossfall_pct = 0.0;       // lateral slope, + falls towards +y
  double grade_pct = 0.0;           // longitudinal, + rises along the road
  double superelevation_runoff_m = 20.0;  // cross slope changes linearly over this length, centred on joints
  std::vector<Patch> patches;
  std::vector<Bump> bumps;
  Roughness roughness;
  std::optional<ImportedSurface> imported;
  int off_road_surface = -1;        // -1: a wheel leaving the mesh ends the run
};

// ---- The built mesh ----
struct RoadNode {
  double x, y, z;
  float mu_long_peak, mu_long_slide, mu_lat_peak, mu_lat_slide, slip_peak;
  std::uint16_t surface;
};
// Sets a node's friction from its surface's (stored as float, the mesh's precision).
void set_node_friction(RoadNode& n, const SurfaceFriction& f);
struct RoadTriangle { std::uint32_t n[3]; };
struct RoadMarking {
  enum class Kind { edge, lane, centre } kind = Kind::edge;
  bool dashed = false;
  std::vector<Vec2> points_m;
};

// A triangulated pavement with O(1) point location through a uniform grid of cells.
// Coordinates are the plan's (x, y), z up; for generated roads see road_to_plan().
class RoadMesh : public Terrain {
 public:
  // Takes a finished mesh, orients triangles counter-clockwise in plan and builds the cell index.
  // `surface_names` index = RoadNode::surface. `off_road` < 0: no ground outside the mesh.
  // Throws InputError for an empty mesh, non-finite nodes, bad indices or degenerate (vertical) footprints.
  RoadMesh(std::vector<RoadNode> nodes, std::vector<RoadTriangle> triangles, std::vector<std::string> surface_names,
           int off_road_surface = -1, SurfaceFriction off_road_friction = {});

  bool sample(double x, double y, TerrainSample& out) const override;  // O(1), thread-safe, no allocation
  bool planar_between(int a, int b) const override;
  int locate(double x, double y) const;  // triangle index containing (x, y), -1 outside

  const std::vector<RoadNode>& nodes() const { return nodes_; }
  const std::vector<RoadTriangle>& triangles() const { return tris_.vector(); }
  const std::vector<std::string>& surface_names() const { return surface_names_; }
  const std::vector<RoadMarking>& markings() const { return markings_; }
  const std::vector<std::vector<Vec2>>& bump_outlines() const { return bump_outlines_; }
  void set_drawing(std::vector<RoadMarking> markings, std::vector<std::vector<Vec2>> bump_outlines);

  Vec2 bbox_min() const { return bbox_min_; }
  Vec2 bbox_max() const { return bbox_max_; }
  size_t element_count() const { return tris_.size(); }
  // Nodes, triangles, corners, normals, neighbours, planar flags, cell index, off-road field.
  size_t memory_bytes() const;
  double cell_size_m() const { return cell_; }
  int off_road_surface() const { return off_road_surface_; }  // -1: no ground outside the mesh
  // Throws InputError when two footprints overlap (imported meshes; generated ones are correct by construction).
  void check_no_overlap() const;
  // The same mesh with every node's friction from `surfaces` by its surface id and the given off-road
  // friction: what build_road gives for the same geometry and that table (studies that vary friction only).
  // Throws InputError when the table's names are not the mesh's surface names. Only the nodes are copied: the
  // triangles, normals, neighbours, cell index and off-road field are shared with this mesh (immutable).
  RoadMesh with_friction(const SurfaceTable& surfaces, SurfaceFriction off_road) const;

 private:
  // An immutable array that copies of the mesh share; indexing costs what a vector's does.
  template <class T>
  class Shared {
   public:
    Shared() : Shared(std::vector<T>()) {}
    explicit Shared(std::vector<T> v)
        : v_(std::make_shared<const std::vector<T>>(std::move(v))), p_(v_->data()), n_(v_->size()) {}
    const T& operator[](size_t i) const { return p_[i]; }
    size_t size() const { return n_; }
    bool empty() const { return n_ == 0; }
    const T* begin() const { return p_; }
    const T* end() const { return p_ + n_; }
    const std::vector<T>& vector() const { return *v_; }

   private:
    std::shared_ptr<const std::vector<T>> v_;
    const T* p_;
    size_t n_;
  };

  // A triangle's nodes' coordinates in its order: a point query's edge functions and height read one block
  // instead of three nodes through the triangle's indices. `uniform`: its nodes share one surface and equal
  // friction, so a point inside reads them from the first node (what the interpolation passes through exactly).
  // Friction follows the surface (with_friction), so the flag holds for every friction table.
  struct Corners {
    double x[3], y[3], z[3];
    std::uint32_t first_node;
    bool uniform;
  };

  std::vector<RoadNode> nodes_;
  Shared<RoadTriangle> tris_;
  Shared<Corners> corners_;
  Shared<Vec3> normals_;              // per triangle, unit, z > 0
  Shared<std::int32_t> neighbours_;   // 3 per triangle: across the edge opposite node e; -1 none
  Shared<std::uint8_t> planar_across_;  // 3 per triangle: planar_between it and that neighbour (build_planar)
  std::vector<std::string> surface_names_;
  std::vector<RoadMarking> markings_;
  std::vector<std::vector<Vec2>> bump_outlines_;
  int off_road_surface_;
  SurfaceFriction off_road_friction_;
  Vec2 bbox_min_{0, 0}, bbox_max_{0, 0};
  // Cell grid: origin, size, counts; cell (i, j) lists cell_tris_[cell_start_[k] .. cell_start_[k+1]).
  Vec2 origin_{0, 0};
  double cell_ = 1.0, inv_cell_ = 1.0;
  int nx_ = 0, ny_ = 0;
  Shared<std::uint32_t> cell_start_, cell_tris_;
  Shared<float> corner_z_;  // (nx+1)*(ny+1) heights for the off-road continuation, empty without one

  void build_index();
  void sort_cells_by_overlap(const std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& cell_tris) const;
  void build_neighbours();
  void build_off_road_field();
  void build_planar();
  bool same_plane(int r, int x) const;
  // A hinted element is taken without a search when every edge function of the point exceeds this: the point
  // is then farther inside it than any element's inside tolerance reaches, so locate() would find it too.
  double hint_edge_min_ = 0;

  // Edge functions of (x, y) for triangle tri (their sum is twice its area).
  void edge_functions(int tri, double x, double y, double w[3]) const;
  int find_in_cell(int i, int j, double x, double y, double w[3]) const;
  int locate(double x, double y, double w[3]) const;
  int walk(int tri, double x, double y, double w[3]) const;  // from a hint; -1: not found that way
  void fill(int tri, const double w[3], TerrainSample& out) const;
  void off_road(double x, double y, TerrainSample& out) const;
};

// Generated roads carry on this far behind station 0 (same cross-section), so a car can start at x = 0.
constexpr double kLeadIn_m = 5.0;

// Builds the mesh the spec describes (generated sections or an imported scan). Throws InputError.
RoadMesh build_road(const RoadSpec& spec, const SurfaceTable& surfaces);

// Plan position of road coordinates (s along the reference line, t to its left) of chained sections.
Vec2 road_to_plan(const std::vector<RoadSection>& sections, double s, double t);
double road_length(const std::vector<RoadSection>& sections);

// Names of the materials and meshes in a file assimp can read, sorted and unique (for checking a case's
// material table). Throws InputError when the file cannot be read.
std::vector<std::string> imported_names(const std::string& path);
// Before a mesh file reaches assimp: a regular file of at most 512 MiB whose header (PLY) claims no more
// elements than its bytes can hold, so a 300-byte file cannot make the importer allocate gigabytes. InputError.
void check_mesh_file(const std::string& path);

// Height of a bump's profile at distance u from its centre along the road (0 outside its length).
double bump_height(const Bump& bump, double u);
// ISO 8608 class geometric-mean displacement PSD Gd(n0) at n0 = 0.1 cycles/m, m^3; class 'A'..'F'.
double iso8608_gd0(char iso_class);

}  // namespace crashsim
