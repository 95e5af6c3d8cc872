// The words for the engine's events, shared by the writers: summary.json's "kind" and "label" (app/cli/outputs.cpp)
// and the pictures' labels (app/scene). Header-only: outputs.cpp is also built without the scene library.
#pragma once
#include <array>
#include <optional>
#include <string>

#include "crashsim/results.h"

namespace crashsim {

// The kind as summary.json names it (docs/outputs.md).
inline const char* event_kind_name(EventKind k) {
  static constexpr std::array<const char*, kEventKinds> names = {
      "brake_on", "first_lock", "abs_start", "rim_contact", "left_road",
      "impact_start", "impact_end", "rest", "reaction_start", "action_start"};
  return names[static_cast<size_t>(k)];
}

// The kind of a summary.json name; empty for a name no kind has.
inline std::optional<EventKind> event_kind_named(const std::string& name) {
  for (int k = 0; k < kEventKinds; ++k)
    if (name == event_kind_name(static_cast<EventKind>(k))) return static_cast<EventKind>(k);
  return std::nullopt;
}

// The event in words: "brake on", "first lock fl", "impact 1 start".
inline std::string event_label(EventKind kind, int index) {
  const std::string wheel = index >= 0 && index < kWheels ? kWheelNames[index] : "?";
  const std::string impact = "impact " + std::to_string(index + 1);
  switch (kind) {
    case EventKind::brake_on: return "brake on";
    case EventKind::first_lock: return "first lock " + wheel;
    case EventKind::abs_start: return "ABS active";
    case EventKind::rim_contact: return "rim contact " + wheel;
    case EventKind::left_road: return "left road " + wheel;
    case EventKind::impact_start: return impact + " start";
    case EventKind::impact_end: return impact + " end";
    case EventKind::rest: return "rest";
    case EventKind::reaction_start: return "reaction";
    case EventKind::action_start: return "action";
  }
  return "";
}
inline std::string event_label(const Event& e) { return event_label(e.kind, e.index); }

}  // namespace crashsim
