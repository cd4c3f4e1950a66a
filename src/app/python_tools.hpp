#pragma once
// The Python scripts the binary runs (python/plot_sweep.py after a sweep, python/movie.py for
// `oscillon movie`) and the interpreter that runs them.
#include <string>

namespace osc::app {

// python/<name> next to the binary (build/../python, or an installed share/oscillon/python), or
// in the source tree the binary was built from; "" when there is none.
std::string find_python_script(const std::string& name);

// $OSCILLON_PYTHON, else Debian's /usr/bin/python3 (the python3 that sees numpy, h5py,
// matplotlib and gsd).
std::string python_interpreter();

}  // namespace osc::app
