#pragma once
// RAII for the GLib objects the Aravis back-end and the GigE simulator hold: GObject
// references and GError. One owner each; moving transfers the reference.

#include <memory>
#include <string>

#include <glib-object.h>

namespace pv {

struct GObjectUnref {
  void operator()(gpointer p) const {
    if (p) g_object_unref(p);
  }
};

// Owns one reference of a GObject of type T (ArvCamera, ArvStream, ArvBuffer ...).
template <class T>
using GObjectPtr = std::unique_ptr<T, GObjectUnref>;

// Takes the reference a `_new` function returned.
template <class T>
GObjectPtr<T> adoptGObject(T* p) {
  return GObjectPtr<T>(p);
}

// A GError out-parameter that frees itself: `GErrorBox e; f(..., e.out()); if (e) ...`.
class GErrorBox {
 public:
  GErrorBox() = default;
  GErrorBox(const GErrorBox&) = delete;
  GErrorBox& operator=(const GErrorBox&) = delete;
  ~GErrorBox() { clear(); }

  GError** out() {
    clear();
    return &error_;
  }
  explicit operator bool() const { return error_ != nullptr; }
  std::string message() const { return error_ ? error_->message : std::string(); }
  void clear() {
    if (error_) g_error_free(error_);
    error_ = nullptr;
  }

 private:
  GError* error_ = nullptr;
};

}  // namespace pv
