#pragma once
// Entity: one owned Cyclone DDS entity handle (participant, topic, writer, reader, waitset,
// condition), deleted with dds_delete when the owner goes. Move-only.
//
// Deleting a participant deletes its children too; deleting a child afterwards is harmless
// (dds_delete reports a bad handle, which the destructor ignores). Still, declare the
// Participant before the topics, writers and readers that use it, so they go first.

#include <dds/dds.h>

#include <utility>

namespace startrack::dds {

class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  ~Entity() { reset(); }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }

  dds_entity_t handle() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }
  void reset() {
    if (handle_ > 0) (void)dds_delete(handle_);
    handle_ = 0;
  }

 private:
  dds_entity_t handle_ = 0;
};

}  // namespace startrack::dds
