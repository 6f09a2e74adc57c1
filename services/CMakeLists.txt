# One folder per service executable.
set(EXO_SERVICES can_io sim gait_phase trajectory impedance learner monitor record)
foreach(svc ${EXO_SERVICES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${svc}/CMakeLists.txt)
    add_subdirectory(${svc})
  endif()
endforeach()
