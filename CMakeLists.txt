cmake_minimum_required(VERSION 3.16)
project(motionte_ros)

# One ament_cmake package: rosidl generates the message types into the
# `motionte_ros` Python package, and the hand-written Python package is
# installed into that same package, so `motionte_ros.msg` and
# `motionte_ros.online.predictor` import side by side.

find_package(ament_cmake REQUIRED)
find_package(ament_cmake_python REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Skeleton.msg"
  "msg/MotionForecast.msg"
  "msg/MotionFeatures.msg"
  "msg/ActionEstimate.msg"
  "msg/ForecastError.msg"
  "msg/ZoneStatus.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)
ament_export_dependencies(rosidl_default_runtime)

# The hand-written Python package, beside the generated msg/ module.
install(DIRECTORY motionte_ros/
  DESTINATION ${PYTHON_INSTALL_DIR}/${PROJECT_NAME}
  PATTERN "__pycache__" EXCLUDE
  PATTERN "*.pyc" EXCLUDE
)

# One executable per node under lib/<package>, where `ros2 run` and
# `ros2 launch` look for them.
set(MOTIONTE_NODES predictor_node replay_node evaluator_node zone_node)
foreach(node ${MOTIONTE_NODES})
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${node}")
  file(WRITE "${script}"
    "#!/usr/bin/env python3\n"
    "import sys\n"
    "from motionte_ros.ros.${node} import main\n"
    "sys.exit(main())\n")
  install(PROGRAMS "${script}" DESTINATION lib/${PROJECT_NAME})
endforeach()

# The `motionte` command (train, evaluate, data, bag) for a sourced workspace.
set(cli_script "${CMAKE_CURRENT_BINARY_DIR}/motionte")
file(WRITE "${cli_script}"
  "#!/usr/bin/env python3\n"
  "import sys\n"
  "from motionte_ros.cli import main\n"
  "sys.exit(main())\n")
install(PROGRAMS "${cli_script}" DESTINATION bin)

install(DIRECTORY launch config
  DESTINATION share/${PROJECT_NAME}
)
install(DIRECTORY models/
  DESTINATION share/${PROJECT_NAME}/models
  FILES_MATCHING PATTERN "*.pt"
)
# Real CMU clips for the demo and the default replay (see recordings/README.md).
install(DIRECTORY recordings
  DESTINATION share/${PROJECT_NAME}
)

if(BUILD_TESTING)
  find_package(ament_cmake_pytest REQUIRED)
  ament_add_pytest_test(motionte_ros_tests test
    TIMEOUT 1800
  )
endif()

ament_package()
