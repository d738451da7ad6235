cmake_minimum_required(VERSION 3.0.2)
project(project4)

find_package(catkin REQUIRED)
catkin_python_setup()

# Puts the project's virtual environment first on PATH in every shell that sources the workspace,
# so `#!/usr/bin/env python3` in scripts/ resolves to it (see README, "Quick start").
# The workspace reaches this file through a link: resolve it to find the repository (and its .venv).
get_filename_component(PROJECT4_ROOT "${CMAKE_CURRENT_LIST_FILE}" REALPATH)
get_filename_component(PROJECT4_ROOT "${PROJECT4_ROOT}" DIRECTORY)
set(PROJECT4_VENV "${PROJECT4_ROOT}/.venv")
catkin_add_env_hooks(50.project4_venv SHELLS sh DIRECTORY ${PROJECT4_ROOT}/env-hooks)

catkin_package()

file(GLOB PROJECT4_SCRIPTS ${CMAKE_CURRENT_SOURCE_DIR}/scripts/*)
catkin_install_python(PROGRAMS ${PROJECT4_SCRIPTS}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config maps rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
