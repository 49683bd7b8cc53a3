#pragma once
// Room layouts per S3DIS room type (offices with desks, conference rooms around a long table,
// hallways lined with doors, ...), and single placements that fill in a missing class.
#include <vector>

#include "pointmaml/synth/scene.h"

namespace pointmaml::synth {

/// Lays out a room of `type` in `b`: doors and windows, beams and columns, furniture, clutter.
/// Objects of the `required` classes (S3DIS indices) are placed first, while the room is empty.
void furnish_room(RoomBuilder& b, RoomType type, const std::vector<int>& required = {});

/// Adds one instance of class `label` (S3DIS index) to the room if it fits; false otherwise.
/// Used so that every area holds every class even with few rooms.
bool add_class_instance(RoomBuilder& b, int label);

}  // namespace pointmaml::synth
