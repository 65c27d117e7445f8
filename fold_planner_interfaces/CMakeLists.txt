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
  # ament_lint_auto has no PyPI wheel: used on real ROS installs only.
  find_package(ament_lint_auto REQUIRED)
  ament_lint_auto_find_test_dependencies()
endif()

ament_package()
