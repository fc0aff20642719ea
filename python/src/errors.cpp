// mvnav::Error and its kinds as Python exceptions, each also a subclass of the built-in
// exception a Python caller would catch for it (ValueError, OSError, RuntimeError).
#include "bindings.hpp"

#include "mvnav/error.hpp"

namespace mvnav::python {

namespace {

/// A new exception class mvnav.<name> with the given bases; lives as long as the process
/// (the translator may run at any time, so the class is never released).
PyObject* new_exception(py::module_& m, const char* name, std::initializer_list<PyObject*> bases, const char* doc) {
  py::tuple base_tuple(bases.size());
  std::size_t i = 0;
  for (PyObject* b : bases) base_tuple[i++] = py::reinterpret_borrow<py::object>(b);
  const std::string qualified = std::string("mvnav.") + name;
  PyObject* cls = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, base_tuple.ptr(), nullptr);
  if (cls == nullptr) throw py::error_already_set();
  m.add_object(name, py::reinterpret_borrow<py::object>(cls));
  return cls;  // the new reference is kept on purpose
}

PyObject* g_error = nullptr;
PyObject* g_config = nullptr;
PyObject* g_format = nullptr;
PyObject* g_io = nullptr;
PyObject* g_output = nullptr;
PyObject* g_decode = nullptr;
PyObject* g_interrupted = nullptr;

}  // namespace

void bind_errors(py::module_& m) {
  g_error = new_exception(m, "Error", {PyExc_Exception}, "Root of every error libmvnav raises.");
  g_config = new_exception(m, "ConfigError", {g_error, PyExc_ValueError},
                           "An invalid parameter or setup value (the message names the field and the range).");
  g_format = new_exception(m, "FormatError", {g_error, PyExc_ValueError},
                           "A file that exists but does not hold what was expected.");
  g_io = new_exception(m, "IoError", {g_error, PyExc_OSError}, "A file or device that cannot be opened or read.");
  g_output = new_exception(m, "OutputError", {g_io}, "An output that cannot be written.");
  g_decode = new_exception(m, "DecodeError", {g_error, PyExc_RuntimeError},
                           "A demuxer, decoder or encoder failure; .averror is FFmpeg's AVERROR code (0: none).");
  g_interrupted = new_exception(m, "Interrupted", {g_error, PyExc_RuntimeError},
                                "A blocking operation ended early on the caller's interrupt flag.");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const DecodeError& e) {
      // The code rides on the instance, so `except mvnav.DecodeError as e: e.averror` works.
      py::object inst = py::reinterpret_borrow<py::object>(g_decode)(e.what());
      inst.attr("averror") = e.averror();
      PyErr_SetObject(g_decode, inst.ptr());
    } catch (const OutputError& e) {
      PyErr_SetString(g_output, e.what());
    } catch (const IoError& e) {
      PyErr_SetString(g_io, e.what());
    } catch (const ConfigError& e) {
      PyErr_SetString(g_config, e.what());
    } catch (const FormatError& e) {
      PyErr_SetString(g_format, e.what());
    } catch (const Interrupted& e) {
      PyErr_SetString(g_interrupted, e.what());
    } catch (const Error& e) {
      PyErr_SetString(g_error, e.what());
    }
  });
}

}  // namespace mvnav::python
