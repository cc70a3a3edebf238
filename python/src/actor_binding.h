// rmarl.Actor's C++ side (actor_binding.cc): _rmarl.run_actor and _rmarl.derive_seed.
#ifndef RMARL_PYTHON_SRC_ACTOR_BINDING_H_
#define RMARL_PYTHON_SRC_ACTOR_BINDING_H_

#include <pybind11/pybind11.h>

namespace rmarl::python {

namespace py = pybind11;

void BindActor(py::module_& m);

}  // namespace rmarl::python

#endif  // RMARL_PYTHON_SRC_ACTOR_BINDING_H_
