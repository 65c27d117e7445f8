cmake_minimum_required(VERSION 3.8)
project(fold_planner_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/FoldSpec.msg"
  "msg/Deformation.msg"
  "msg/FoldGoal.msg"
  "msg/PathSegment.msg"
  "srv/SampleDeformations.srv"
  "srv/ForwardKinematics.srv"
  "srv/DescribeFold.srv"
  "srv/SetDeformation.srv"
  "srv/PlanPath.srv"
  "action/ExecutePath.action"
  DEPENDENCIES geometry_msgs trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)

if(BUILD_TESTING)
  # Lint the interfaces where ament_lint_auto is installed; it has no PyPI wheel and is not
  # part of every ROS install, so a colcon build with testing on must not require it.
  find_package(ament_lint_auto QUIET)
  if(ament_lint_auto_FOUND)
    ament_lint_auto_find_test_dependencies()
  endif()
endif()

ament_package()
