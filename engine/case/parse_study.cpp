// The reconstruction keys: `evidence` (what was measured at the scene) and `unknowns` (case values to fit).
// Keys that only some kinds use are read as optional and required per kind here, so the generated schema
// does not demand them of every item.
#include <cmath>

#include "case/reader.h"
#include "crashsim/units.h"
#include "case/source.h"

namespace crashsim {
namespace {

const Range kCoord{-1e5, 1e5};
const Range kTolerance{0.0, 1e4, true};

double need(ObjReader& r, const char* key, Range range, const char* kind) {
  if (!r.has(key)) fail(r.file(), r.pointer(key), std::string("required number is missing for a ") + kind);
  return r.number(key, range, 0.0);
}

void read_point(ObjReader& r, Evidence& e, const char* kind) {
  e.point_m = Vec2(need(r, "x_m", kCoord, kind), need(r, "y_m", kCoord, kind));
  e.tolerance_m = need(r, "tolerance_m", kTolerance, kind);
}

void read_rest(ObjReader& r, Evidence& e) {
  read_point(r, e, "rest position");
  e.has_heading = r.has("heading_deg");
  e.heading_rad = r.number("heading_deg", Range{-360.0, 360.0}, 0.0) * kDeg;
  if (e.has_heading) e.tolerance_rad = need(r, "tolerance_deg", Range{0.0, 180.0, true}, "rest heading") * kDeg;
  else if (r.has("tolerance_deg")) fail(r.file(), r.pointer("tolerance_deg"), "expected heading_deg with it");
}

void read_mark(ObjReader& r, Evidence& e) {
  const std::string wheel = r.choice("wheel", {"fl", "fr", "rl", "rr"}, "fl");
  if (!r.has("wheel")) fail(r.file(), r.pointer("wheel"), "required wheel (fl, fr, rl or rr) is missing for a mark");
  e.wheel = wheel == "fl" ? kFL : wheel == "fr" ? kFR : wheel == "rl" ? kRL : kRR;
  e.mark = r.choice("mark", {"skid", "yaw"}, "skid") == "yaw" ? MarkKind::yaw : MarkKind::skid;
  if (!r.has("mark")) fail(r.file(), r.pointer("mark"), "required mark kind (skid or yaw) is missing");
  if (!r.has("points_m")) fail(r.file(), r.pointer("points_m"), "required list of [x, y] points is missing");
  e.points_m = r.points2("points_m", 1, 10000, kCoord);
  e.tolerance_m = need(r, "tolerance_m", kTolerance, "mark");
}

void read_timed(ObjReader& r, Evidence& e, const char* kind) {
  e.t_s = need(r, "t_s", Range{-3600.0, 3600.0}, kind);
  e.event = r.choice("event", {"start", "brake_on", "first_lock", "abs_start", "impact", "rest"}, "start");
}

// The index of the vehicle named at `key` among `names` (the case's vehicles list; empty for the single-vehicle
// form, which names none). Required with several vehicles unless `optional`; -1 when absent and optional.
int vehicle_index(ObjReader& r, const char* key, const std::vector<std::string>& names, bool optional,
                  std::string& name) {
  name = r.string(key, "");
  if (names.empty()) {
    if (!name.empty()) fail(r.file(), r.pointer(key), "expected no vehicle name: this case has one vehicle (got " + crashsim::quoted(name) + ")");
    return optional ? -1 : 0;
  }
  if (name.empty()) {
    if (optional) return -1;
    if (names.size() == 1) return 0;
    fail(r.file(), r.pointer(key), "required vehicle name is missing: the case has several vehicles");
  }
  for (size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return int(k);
  std::string known;
  for (const std::string& n : names) known += (known.empty() ? "" : ", ") + crashsim::quoted(n);
  fail(r.file(), r.pointer(key), "expected the name of one of the case's vehicles (" + known + "; got " + crashsim::quoted(name) + ")");
}

Evidence read_evidence(const Json& item, const std::string& file, const std::string& ptr,
                       const std::vector<std::string>& names) {
  ObjReader r(item, file, ptr);
  Evidence e;
  const std::string kind = r.choice("kind", {"rest", "mark", "position", "speed", "impact"}, nullptr);
  e.vehicle_index = vehicle_index(r, "vehicle", names, false, e.vehicle);
  e.label = r.string("label", "");
  e.source = r.string("source", "");
  if (kind == "rest") {
    e.kind = EvidenceKind::rest;
    read_rest(r, e);
  } else if (kind == "mark") {
    e.kind = EvidenceKind::mark;
    read_mark(r, e);
  } else if (kind == "position") {
    e.kind = EvidenceKind::position;
    read_timed(r, e, "position");
    read_point(r, e, "position");
  } else if (kind == "speed") {
    e.kind = EvidenceKind::speed;
    read_timed(r, e, "speed");
    e.speed_mps = need(r, "speed_kmh", Range{0.0, 300.0}, "speed") * kKmh;
    e.tolerance_mps = need(r, "tolerance_kmh", kTolerance, "speed") * kKmh;
  } else {
    e.kind = EvidenceKind::impact;
    read_point(r, e, "impact");
    e.guardrail = r.integer("guardrail", 0, 999, -1);
    e.other_index = vehicle_index(r, "other_vehicle", names, true, e.other_vehicle);
    if (e.other_index >= 0 && e.guardrail >= 0)
      fail(file, ptr + "/other_vehicle", "expected a guardrail or another vehicle as what was struck, not both");
    if (e.other_index >= 0 && e.other_index == e.vehicle_index)
      fail(file, ptr + "/other_vehicle", "expected a vehicle other than the item's own (" + crashsim::quoted(e.vehicle) + ")");
  }
  r.finish();
  return e;
}

Unknown read_unknown(const Json& item, const std::string& file, const std::string& ptr) {
  ObjReader r(item, file, ptr);
  Unknown u;
  u.pointer = r.string("pointer");
  if (u.pointer.empty() || u.pointer[0] != '/')
    fail(file, ptr + "/pointer", "expected a JSON pointer such as \"/initial/speed_kmh\" (got \"" + u.pointer + "\")");
  u.min = r.number("min", Range{-1e9, 1e9});
  u.max = r.number("max", Range{-1e9, 1e9});
  r.finish();
  if (!(u.max > u.min)) fail(file, ptr + "/max", "expected max above min (got " + describe(Json(u.max)) + ")");
  return u;
}

}  // namespace

const char* to_string(EvidenceKind k) {
  switch (k) {
    case EvidenceKind::rest: return "rest";
    case EvidenceKind::mark: return "mark";
    case EvidenceKind::position: return "position";
    case EvidenceKind::speed: return "speed";
    case EvidenceKind::impact: return "impact";
  }
  return "?";
}

const char* to_string(MarkKind k) { return k == MarkKind::yaw ? "yaw" : "skid"; }

StudySpec read_study_lists(ObjReader& top, const std::string& file, const std::vector<std::string>& vehicle_names) {
  StudySpec s;
  if (const Json* list = top.array("evidence", 0, 10000))
    for (size_t i = 0; i < list->size(); ++i)
      s.evidence.push_back(read_evidence((*list)[i], file, "/evidence/" + std::to_string(i), vehicle_names));
  if (const Json* list = top.array("unknowns", 0, 16)) {
    for (size_t i = 0; i < list->size(); ++i) {
      s.unknowns.push_back(read_unknown((*list)[i], file, "/unknowns/" + std::to_string(i)));
      for (size_t k = 0; k < i; ++k)
        if (s.unknowns[k].pointer == s.unknowns[i].pointer)
          fail(file, "/unknowns/" + std::to_string(i) + "/pointer", "expected each pointer once (also in item " +
                                                                     std::to_string(k) + ")");
    }
  }
  return s;
}

StudySpec read_study(const CaseSource& source, const std::vector<CaseValue>& values) {
  const Json j = apply_values(source, values);
  ObjReader top(j, source.path, "");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "evidence" && it.key() != "unknowns") top.ignore(it.key().c_str());
  std::vector<std::string> names;  // load_case has checked them: unique, non-empty strings
  if (j.contains("vehicles") && j["vehicles"].is_array())
    for (const Json& v : j["vehicles"])
      names.push_back(v.is_object() && v.contains("name") && v["name"].is_string() ? v["name"].get<std::string>() : "");
  StudySpec s = read_study_lists(top, source.path, names);
  top.finish();
  return s;
}

}  // namespace crashsim
