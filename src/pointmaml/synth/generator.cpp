#include "pointmaml/synth/generator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <memory>
#include <numeric>
#include <set>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/config.h"
#include "pointmaml/core/progress.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/core/thread_pool.h"
#include "pointmaml/synth/clutter.h"
#include "pointmaml/synth/furnish.h"
#include "pointmaml/synth/styles.h"
#include "pointmaml/synth/writer.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

using synth::AreaStyle;
using synth::RoomBuilder;
using synth::RoomType;
using synth::Vec3;

// Streams apart from the per-room ones (which use the plain seed).
constexpr uint64_t kAreaSalt = 0xA4EA5A17ULL;
constexpr uint64_t kLayoutSalt = 0x1A7017ULL;
constexpr const char* kManifest = "synth_manifest.json";
constexpr const char* kFormat = "pointmaml-synth/1";

uint64_t room_seed(uint64_t seed, int64_t global_index) {
  return Rng::derive(seed, static_cast<uint64_t>(global_index)).next_u64();
}

double mm(double v) { return std::round(v * 1000.0) / 1000.0; }

// The area's room types: an office, a hallway and the area's signature room first, the rest
// drawn from the style's mix; then shuffled so that room order says nothing about type.
std::vector<RoomType> room_types(const AreaStyle& style, int n, Rng& rng) {
  std::vector<RoomType> types;
  const RoomType first[] = {RoomType::kOffice, RoomType::kHallway, style.signature_room};
  for (RoomType t : first)
    if (static_cast<int>(types.size()) < n) types.push_back(t);
  const double total = std::accumulate(style.room_mix.begin(), style.room_mix.end(), 0.0);
  while (static_cast<int>(types.size()) < n) {
    double pick = rng.uniform(0, total);
    int k = 0;
    while (k + 1 < synth::kRoomTypes && pick >= style.room_mix[static_cast<size_t>(k)])
      pick -= style.room_mix[static_cast<size_t>(k++)];
    types.push_back(static_cast<RoomType>(k));
  }
  rng.shuffle(types);
  return types;
}

// Rooms best suited to receive an object of a missing class come first.
std::vector<int> fix_order(const std::vector<SynthRoomSpec>& specs, int label) {
  std::vector<int> order(specs.size());
  std::iota(order.begin(), order.end(), 0);
  auto score = [&](int i) {
    const SynthRoomSpec& s = specs[static_cast<size_t>(i)];
    double a = s.size.x * s.size.y;
    const bool furniture = label == kTable || label == kChair || label == kSofa || label == kBookcase;
    if (furniture && (s.type == RoomType::kHallway || s.type == RoomType::kWC)) a *= 0.1;
    return a;
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return score(a) > score(b); });
  return order;
}

// Files under root/Area_*/ that this run did not write (an earlier run's rooms, instances or
// interrupted temp files) would corrupt the dataset: remove them and the folders left empty.
void remove_stale_files(const fs::path& root, const std::set<std::string>& keep) {
  std::error_code ec;
  std::vector<fs::path> dirs;
  for (const auto& top : fs::directory_iterator(root, ec)) {
    const std::string name = top.path().filename().string();
    if (!top.is_directory(ec) || name.rfind("Area_", 0) != 0) continue;
    dirs.push_back(top.path());
    for (auto it = fs::recursive_directory_iterator(top.path(), ec); it != fs::recursive_directory_iterator();
         it.increment(ec)) {
      if (ec) break;
      if (it->is_directory(ec)) {
        dirs.push_back(it->path());
        continue;
      }
      const std::string rel = fs::relative(it->path(), root, ec).generic_string();
      const std::string file = it->path().filename().string();
      const bool ours =
          file.size() > 4 && (file.compare(file.size() - 4, 4, ".txt") == 0 || file.find(".tmp.") != std::string::npos);
      if (ours && !keep.count(rel)) fs::remove(it->path(), ec);
    }
  }
  // Deepest first; removing a folder that is not empty fails harmlessly.
  std::sort(dirs.begin(), dirs.end(),
            [](const fs::path& a, const fs::path& b) { return a.string().size() > b.string().size(); });
  for (const fs::path& d : dirs) fs::remove(d, ec);
}

// Domain randomisation of one room's scan (see SynthOptions::randomize).
void randomize_scan(synth::ScanSetup& setup, const SynthRoomSpec& spec, double r, Rng& rng) {
  setup.occlusion = true;
  setup.exposure *= std::exp(rng.uniform(-0.45, 0.35) * r);
  setup.white_balance = {setup.white_balance.r * (1 + rng.uniform(-0.15, 0.15) * r),
                         setup.white_balance.g * (1 + rng.uniform(-0.15, 0.15) * r),
                         setup.white_balance.b * (1 + rng.uniform(-0.15, 0.15) * r)};
  setup.colour_noise *= std::exp(rng.uniform(-0.3, 0.8) * r);
  setup.sensor_noise *= std::exp(rng.uniform(-0.2, 1.0) * r);
  // Walls, floor and ceiling not quite flat: bows of up to 1.5 cm over 1.5-4 m.
  setup.wave = rng.uniform(0.0, 0.015) * r;
  setup.wave_length = rng.uniform(1.5, 4.0);
  setup.wave_phase = {rng.uniform(0, 2 * synth::kPi), rng.uniform(0, 2 * synth::kPi), rng.uniform(0, 2 * synth::kPi)};
  // Virtual scans from 0.45-0.9 of the ceiling height (DODA, ECCV 2022), not only from eye level.
  const double floor_z = spec.origin.z, height = spec.size.z;
  for (synth::Vec3& sc : setup.scanners) {
    const double h = sc.z - floor_z;
    sc.z = floor_z + h + (rng.uniform(0.45, 0.9) * height - h) * r;
  }
}

// Missing patches: up to 5·r dropouts of radius 0.15-0.5 m around random scanned points.
void drop_patches(std::vector<synth::SampledPoint>& points, double r, Rng& rng) {
  const int holes = static_cast<int>(std::lround(rng.uniform(0, 5) * r));
  if (points.empty() || holes == 0) return;
  std::vector<std::pair<synth::Vec3, double>> spheres;
  for (int k = 0; k < holes; ++k)
    spheres.push_back(
        {points[static_cast<size_t>(rng.uniform_int(static_cast<int64_t>(points.size())))].p, rng.uniform(0.15, 0.5)});
  auto dropped = [&](const synth::SampledPoint& q) {
    for (const auto& [c, radius] : spheres)
      if (synth::norm(q.p - c) < radius) return true;
    return false;
  };
  points.erase(std::remove_if(points.begin(), points.end(), dropped), points.end());
}

// One area being laid out. The builders keep references to the specs, the style and the streams:
// a plan stays where it was made.
struct AreaPlan {
  AreaPlan(int area_, const SynthOptions& options_)
      : area(area_),
        options(options_),
        style(synth::area_style(area_)),
        n(options_.rooms_per_area),
        specs(static_cast<size_t>(n)),
        rngs(static_cast<size_t>(n)),
        builders(static_cast<size_t>(n)) {}
  AreaPlan(const AreaPlan&) = delete;
  AreaPlan& operator=(const AreaPlan&) = delete;

  // Lays out room i from its own stream (0 first; a re-plan with required classes uses 1).
  void plan_room(size_t i, const std::vector<int>& required, uint64_t stream) {
    SynthRoomSpec& s = specs[i];
    s.objects.clear();
    s.solids.clear();
    s.surfaces.clear();
    s.openings.clear();
    rngs[i] = Rng::derive(room_seed(options.seed, s.global_index), 2 + stream);
    builders[i] = std::make_unique<RoomBuilder>(s, style, rngs[i]);
    synth::furnish_room(*builders[i], s.type, required);
    if (options.randomize > 0) {
      // Building-site clutter on what floor is left, from a stream of its own: the room's shell,
      // scanners and lights (drawn later from rngs[i]) stay those of the plain room.
      const Rng after_furniture = rngs[i];
      rngs[i] = Rng::derive(room_seed(options.seed, s.global_index), 0x517e + stream);
      synth::add_site_clutter(*builders[i], options.randomize);
      rngs[i] = after_furniture;
    }
  }

  std::vector<int> rooms_with(int label) const {
    std::vector<int> out;
    for (int i = 0; i < n; ++i)
      for (const SynthObject& o : specs[static_cast<size_t>(i)].objects)
        if (o.label == label) {
          out.push_back(i);
          break;
        }
    return out;
  }

  const int area;
  const SynthOptions& options;
  const AreaStyle style;
  const int n;
  std::vector<SynthRoomSpec> specs;
  std::vector<Rng> rngs;  // fixed addresses: the builders keep references
  std::vector<std::unique_ptr<RoomBuilder>> builders;
};

// Each room's type, size (from its own stream) and first layout.
void start_rooms(AreaPlan& plan, const std::vector<RoomType>& types) {
  for (int i = 0; i < plan.n; ++i) {
    SynthRoomSpec& s = plan.specs[static_cast<size_t>(i)];
    s.area = plan.area;
    s.index = i;
    s.global_index = static_cast<int64_t>(plan.area - 1) * plan.n + i;
    s.type = types[static_cast<size_t>(i)];
    Rng size_rng = Rng::derive(room_seed(plan.options.seed, s.global_index), 0);
    s.size = synth::room_size(s.type, plan.style, size_rng);
    plan.plan_room(static_cast<size_t>(i), {}, 0);
  }
}

// Every class somewhere in the area, as in each S3DIS area: a class no room got is required
// in the room best suited to it, which is laid out again with it placed first (keeping the
// classes only that room had).
void give_every_class_a_room(AreaPlan& plan) {
  const int n = plan.n;
  std::vector<std::vector<int>> required(static_cast<size_t>(n));
  for (int label = 0; label < kSynthClasses; ++label)
    if (plan.rooms_with(label).empty())
      required[static_cast<size_t>(fix_order(plan.specs, label).front())].push_back(label);
  for (int i = 0; i < n; ++i) {
    auto& req = required[static_cast<size_t>(i)];
    if (req.empty()) continue;
    for (int label = 0; label < kSynthClasses; ++label) {
      const auto w = plan.rooms_with(label);
      if (w.size() == 1 && w[0] == i && std::find(req.begin(), req.end(), label) == req.end()) req.push_back(label);
    }
    plan.plan_room(static_cast<size_t>(i), req, 1);
  }
  for (int label = 0; label < kSynthClasses; ++label) {
    if (!plan.rooms_with(label).empty()) continue;
    for (int i : fix_order(plan.specs, label))
      if (synth::add_class_instance(*plan.builders[static_cast<size_t>(i)], label)) break;
  }
}

// Names as in S3DIS: type_k, numbered per type in room order.
void name_rooms(std::vector<SynthRoomSpec>& specs) {
  std::array<int, synth::kRoomTypes> counts{};
  for (SynthRoomSpec& s : specs)
    s.name = std::string(synth::room_type_name(s.type)) + "_" + std::to_string(++counts[static_cast<size_t>(s.type)]);
}

// Floor plan: rooms side by side in rows with walls between, at an area-specific offset.
void lay_out_floor_plan(AreaPlan& plan) {
  const std::vector<SynthRoomSpec>& specs = plan.specs;
  Rng layout = Rng::derive(plan.options.seed ^ kLayoutSalt, static_cast<uint64_t>(plan.area));
  const double ox = mm(layout.uniform(-25, 15)), oy = mm(layout.uniform(-15, 25));
  double total = 0;
  for (const SynthRoomSpec& s : specs) total += s.size.x * s.size.y;
  const double row_limit = std::max(20.0, 1.6 * std::sqrt(total));
  double x = 0, y = 0, row_depth = 0;
  for (size_t i = 0; i < specs.size(); ++i) {
    const Vec3 size = specs[i].size;
    if (x > 0 && x + size.x > row_limit) {
      x = 0;
      y += row_depth + mm(layout.uniform(0.2, 0.35));
      row_depth = 0;
    }
    plan.builders[i]->finish({mm(ox + x), mm(oy + y), 0});
    x += size.x + mm(layout.uniform(0.2, 0.35));
    row_depth = std::max(row_depth, size.y);
  }
}

// ---- writing a dataset -----------------------------------------------------------------------

// What the manifest and the report keep of a written room.
struct DoneRoom {
  int area;
  std::string name;
  RoomType type;
  Vec3 origin, size;
  WrittenRoom written;
  std::array<int64_t, kSynthClasses> class_points{};
  int64_t points = 0;
};

// Refuse to mix our files into someone else's folder.
void claim_folder(const std::string& out_dir, const std::string& manifest_path) {
  const fs::path root(out_dir);
  std::error_code ec;
  if (fs::exists(root, ec)) {
    PM_CHECK(fs::is_directory(root, ec), out_dir,
             ": expected a folder for the dataset, got a file; choose another --out");
    if (fs::directory_iterator(root, ec) != fs::directory_iterator())
      PM_CHECK(fs::exists(manifest_path, ec), out_dir,
               ": expected an empty folder or an earlier `pointmaml synth` output (with ", kManifest,
               "), got a folder with other files; choose another --out or empty it");
  }
  ensure_directory(out_dir);
}

Json options_json(const SynthOptions& options) {
  return {{"areas", options.areas},
          {"rooms_per_area", options.rooms_per_area},
          {"density", options.density},
          {"seed", options.seed},
          {"randomize", options.randomize}};
}

DoneRoom write_room(const std::string& out_dir, const SynthRoomSpec& spec, const SynthOptions& options) {
  DoneRoom d;
  const SynthRoom r = sample_room(spec, options);
  d.written =
      write_s3dis_room(out_dir + "/Area_" + std::to_string(spec.area), spec.name, r.room, r.object, spec.objects);
  for (int32_t l : r.room.label) ++d.class_points[static_cast<size_t>(l)];
  d.points = r.room.size();
  d.area = spec.area;
  d.name = spec.name;
  d.type = spec.type;
  d.origin = spec.origin;
  d.size = spec.size;
  return d;
}

// Areas are planned in batches of at least a few rooms per thread, so that memory holds
// only the layouts in flight however many areas are asked for.
std::vector<DoneRoom> write_rooms(const std::string& out_dir, const SynthOptions& options) {
  std::vector<DoneRoom> done;
  done.reserve(static_cast<size_t>(options.areas) * static_cast<size_t>(options.rooms_per_area));
  const size_t batch_rooms = 4 * static_cast<size_t>(resolve_threads(options.threads));
  ProgressBar bar(static_cast<int64_t>(options.areas) * options.rooms_per_area, "synth", "rooms");
  for (int next = 1; next <= options.areas;) {
    std::vector<SynthRoomSpec> batch;
    while (next <= options.areas && (batch.empty() || batch.size() < batch_rooms))
      for (SynthRoomSpec& s : plan_area(next++, options)) batch.push_back(std::move(s));
    const size_t first = done.size();
    done.resize(first + batch.size());
    parallel_for(static_cast<int64_t>(batch.size()), options.threads, [&](int64_t i) {
      const SynthRoomSpec& spec = batch[static_cast<size_t>(i)];
      done[first + static_cast<size_t>(i)] = write_room(out_dir, spec, options);
      bar.advance(1, spec.name);
    });
  }
  bar.finish();
  return done;
}

SynthReport tally(const std::vector<DoneRoom>& done, const SynthOptions& options) {
  SynthReport report;
  report.areas = options.areas;
  report.rooms = static_cast<int>(done.size());
  report.area_points.assign(static_cast<size_t>(options.areas), 0);
  for (const DoneRoom& d : done) {
    report.area_points[static_cast<size_t>(d.area - 1)] += d.points;
    report.points += d.points;
    report.files += static_cast<int64_t>(d.written.files.size());
    report.bytes += d.written.bytes;
    for (int c = 0; c < kSynthClasses; ++c)
      report.class_points[static_cast<size_t>(c)] += d.class_points[static_cast<size_t>(c)];
  }
  return report;
}

// The manifest's areas (style and rooms of each) and, in the same order, the files written.
Json area_entries(const std::vector<DoneRoom>& done, int areas, Json& files) {
  Json out = Json::array();
  for (int a = 1; a <= areas; ++a) {
    const AreaStyle style = synth::area_style(a);
    Json area = {
        {"area", a}, {"name", "Area_" + std::to_string(a)}, {"building", style.building}, {"style", style.summary}};
    Json rooms = Json::array();
    for (const DoneRoom& d : done) {
      if (d.area != a) continue;
      rooms.push_back({{"name", d.name},
                       {"type", synth::room_type_name(d.type)},
                       {"points", d.points},
                       {"objects", d.written.files.size() - 1},
                       {"origin", {d.origin.x, d.origin.y, d.origin.z}},
                       {"size", {d.size.x, d.size.y, d.size.z}}});
      for (const std::string& f : d.written.files) files.push_back("Area_" + std::to_string(a) + "/" + f);
    }
    area["rooms"] = rooms;
    out.push_back(area);
  }
  return out;
}

Json final_manifest(const std::vector<DoneRoom>& done, const SynthOptions& options, const SynthReport& report) {
  Json manifest;
  manifest["format"] = kFormat;
  manifest["complete"] = true;
  manifest["layout"] = "Stanford3dDataset_v1.2_Aligned_Version (Area_k/<room>/Annotations/<class>_<i>.txt)";
  manifest["options"] = options_json(options);
  manifest["classes"] = Json::array();
  for (const char* c : synth_class_names()) manifest["classes"].push_back(c);
  Json files = Json::array();
  manifest["areas"] = area_entries(done, options.areas, files);
  manifest["files"] = files;
  Json per_class = Json::object();
  for (int c = 0; c < kSynthClasses; ++c)
    per_class[synth_class_names()[static_cast<size_t>(c)]] = report.class_points[static_cast<size_t>(c)];
  manifest["points"] = report.points;
  manifest["class_points"] = per_class;
  return manifest;
}

}  // namespace

void check_synth_options(const SynthOptions& o) {
  PM_CHECK(o.areas >= 1 && o.areas <= 99, "synth: expected --areas in 1..99, got ", o.areas);
  PM_CHECK(o.rooms_per_area >= 1 && o.rooms_per_area <= 999, "synth: expected --rooms-per-area in 1..999, got ",
           o.rooms_per_area);
  PM_CHECK(std::isfinite(o.density) && o.density > 0 && o.density <= 100000,
           "synth: expected --density in (0, 100000] points per m², got ", o.density, " (S3DIS is about 8000)");
  PM_CHECK(o.threads >= 0, "synth: expected threads >= 0 (0: all cores), got ", o.threads);
  PM_CHECK(std::isfinite(o.randomize) && o.randomize >= 0 && o.randomize <= 1,
           "synth: expected --randomize in [0, 1], got ", o.randomize);
}

std::vector<SynthRoomSpec> plan_area(int area, const SynthOptions& options) {
  check_synth_options(options);
  PM_CHECK(area >= 1 && area <= 99, "plan_area: expected an area number in 1..99, got ", area);
  AreaPlan plan(area, options);
  Rng area_rng = Rng::derive(options.seed ^ kAreaSalt, static_cast<uint64_t>(area));
  start_rooms(plan, room_types(plan.style, plan.n, area_rng));
  give_every_class_a_room(plan);
  name_rooms(plan.specs);
  lay_out_floor_plan(plan);
  return std::move(plan.specs);
}

SynthRoom sample_room(const SynthRoomSpec& spec, const SynthOptions& options) {
  check_synth_options(options);
  synth::ScanSetup setup = spec.scan;
  setup.density = options.density;
  Rng rng = Rng::derive(room_seed(options.seed, spec.global_index), 1);
  Rng dr_rng = Rng::derive(room_seed(options.seed, spec.global_index), 2);
  if (options.randomize > 0) randomize_scan(setup, spec, options.randomize, dr_rng);
  std::vector<synth::SampledPoint> points = synth::sample_surfaces(spec.surfaces, spec.solids, setup, rng);
  if (options.randomize > 0) drop_patches(points, options.randomize, dr_rng);

  // Group points by object (stable) in the order of the annotation files' names (class name,
  // then instance), so that the room file, the annotation files read in natural order and the
  // in-memory room all list the points alike.
  const size_t n_obj = spec.objects.size();
  std::vector<size_t> order(n_obj);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return std::strcmp(synth_class_names()[static_cast<size_t>(spec.objects[a].label)],
                       synth_class_names()[static_cast<size_t>(spec.objects[b].label)]) < 0;
  });
  std::vector<size_t> rank(n_obj);
  for (size_t k = 0; k < n_obj; ++k) rank[order[k]] = k;
  std::vector<size_t> start(n_obj + 1, 0);
  for (const auto& p : points) ++start[rank[static_cast<size_t>(p.object)] + 1];
  for (size_t k = 0; k < n_obj; ++k) start[k + 1] += start[k];
  SynthRoom out;
  out.room.name = "Area_" + std::to_string(spec.area) + "_" + spec.name;
  out.room.xyz.resize(points.size() * 3);
  out.room.rgb.resize(points.size() * 3);
  out.room.label.resize(points.size());
  out.object.resize(points.size());
  for (const auto& p : points) {
    const size_t k = start[rank[static_cast<size_t>(p.object)]]++;
    // Millimetre-rounded so that the in-memory room equals the parsed text file.
    out.room.xyz[3 * k] = static_cast<float>(mm(p.p.x));
    out.room.xyz[3 * k + 1] = static_cast<float>(mm(p.p.y));
    out.room.xyz[3 * k + 2] = static_cast<float>(mm(p.p.z));
    out.room.rgb[3 * k] = p.r;
    out.room.rgb[3 * k + 1] = p.g;
    out.room.rgb[3 * k + 2] = p.b;
    out.room.label[k] = spec.objects[static_cast<size_t>(p.object)].label;
    out.object[k] = p.object;
  }
  return out;
}

Room generate_room(const SynthRoomSpec& spec, const SynthOptions& options) { return sample_room(spec, options).room; }

Room generate_room(int area, int room_index, const SynthOptions& options) {
  PM_CHECK(room_index >= 0 && room_index < options.rooms_per_area, "generate_room: expected a room index in 0..",
           options.rooms_per_area - 1, ", got ", room_index);
  const std::vector<SynthRoomSpec> specs = plan_area(area, options);
  return generate_room(specs[static_cast<size_t>(room_index)], options);
}

std::vector<Room> generate_area(int area, const SynthOptions& options) {
  const std::vector<SynthRoomSpec> specs = plan_area(area, options);
  std::vector<Room> rooms(specs.size());
  parallel_for(static_cast<int64_t>(specs.size()), options.threads, [&](int64_t i) {
    rooms[static_cast<size_t>(i)] = generate_room(specs[static_cast<size_t>(i)], options);
  });
  return rooms;
}

SynthReport generate_dataset(const std::string& out_dir, const SynthOptions& options) {
  check_synth_options(options);
  PM_CHECK(!out_dir.empty(), "synth: expected an output folder (--out), got an empty path");
  const auto t0 = std::chrono::steady_clock::now();
  const std::string manifest_path = (fs::path(out_dir) / kManifest).string();
  claim_folder(out_dir, manifest_path);
  // The folder is ours from now on, and incomplete until the final manifest replaces this one.
  save_json(manifest_path, Json{{"format", kFormat}, {"complete", false}, {"options", options_json(options)}});

  const std::vector<DoneRoom> done = write_rooms(out_dir, options);
  SynthReport report = tally(done, options);
  const Json manifest = final_manifest(done, options, report);
  std::set<std::string> new_files;
  for (const Json& f : manifest["files"]) new_files.insert(f.get<std::string>());
  remove_stale_files(fs::path(out_dir), new_files);
  // One flush for thousands of files; the manifest, written last, marks the dataset complete.
  sync_filesystem(out_dir);
  save_json(manifest_path, manifest);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace pointmaml
