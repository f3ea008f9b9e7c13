// The list of camera models. Adding a model (a double sphere, a spline correction) is one header
// with the class template (see kannala_brandt4.h for the members every model has), one value in
// CameraModelType, and one entry in CameraModels below; Camera, the camera files and the typed
// tests pick it up from here.
#pragma once

#include <type_traits>
#include <variant>

#include "pickplace/camera/camera_model_type.h"
#include "pickplace/camera/kannala_brandt4.h"
#include "pickplace/camera/pinhole_radtan.h"
#include "pickplace/camera/scaramuzza.h"

namespace pickplace::camera {

template <template <typename> class... Models>
struct CameraModelList {
  static constexpr int kCount = sizeof...(Models);
  // std::variant over the models on scalar T, e.g. Variant<double> for the runtime Camera.
  template <typename T>
  using Variant = std::variant<Models<T>...>;
  // Calls f(Model<T>{}-typed tag) for each model: f.template operator()<Model<T>>().
  template <typename T, typename F>
  static void ForEach(F&& f) {
    (f.template operator()<Models<T>>(), ...);
  }
};

namespace internal {
template <typename Model, typename T>
struct RebindScalar;
template <template <typename> class Model, typename S, typename T>
struct RebindScalar<Model<S>, T> {
  using Type = Model<T>;
};
}  // namespace internal

// The same model on another scalar: ModelWithScalar<KannalaBrandt4<double>, Jet> is
// KannalaBrandt4<Jet>. For code templated on a double model that needs its Jet twin.
template <typename Model, typename T>
using ModelWithScalar = typename internal::RebindScalar<Model, T>::Type;

// Every camera model, in CameraModelType order.
using CameraModels = CameraModelList<KannalaBrandt4, Scaramuzza, PinholeRadtan>;

}  // namespace pickplace::camera
