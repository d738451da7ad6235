cmake_minimum_required(VERSION 3.0.2)
project(project4)

find_package(catkin REQUIRED)
catkin_python_setup()

# Puts the project's virtual environment first on PATH in every shell that sources the workspace,
# so `#!/usr/bin/env python3` in scripts/ resolves to it (see README, "Set-up").
set(PROJECT4_VENV "${CMAKE_CURRENT_SOURCE_DIR}/.venv")
catkin_add_env_hooks(50.project4_venv SHELLS sh DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/env-hooks)

catkin_package()

file(GLOB PROJECT4_SCRIPTS ${CMAKE_CURRENT_SOURCE_DIR}/scripts/*)
catkin_install_python(PROGRAMS ${PROJECT4_SCRIPTS}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config maps rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
