# The Python package's compiled core (octrace._core, nanobind), built by `pip install .`
# (scikit-build-core runs this project with OCTRACE_PYTHON=ON) or by hand with
# -DOCTRACE_PYTHON=ON -Dnanobind_DIR=$(python -m nanobind --cmake_dir).
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT nanobind_DIR)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir OUTPUT_VARIABLE nanobind_DIR
                  OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE found)
  if(NOT found EQUAL 0)
    message(FATAL_ERROR "octrace: OCTRACE_PYTHON needs nanobind for ${Python_EXECUTABLE} (pip install nanobind)")
  endif()
endif()
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(_core NB_STATIC src/core.cpp)
target_link_libraries(_core PRIVATE octrace)
# The typed stub of the compiled module, generated from it (nanobind's stubgen).
nanobind_add_stub(_core_stub MODULE _core OUTPUT _core.pyi PYTHON_PATH $<TARGET_FILE_DIR:_core> DEPENDS _core)
install(TARGETS _core LIBRARY DESTINATION octrace COMPONENT python)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_core.pyi DESTINATION octrace COMPONENT python)
