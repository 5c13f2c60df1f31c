# Python gRPC stubs for clients/python, generated from proto/ into build/python at build time.
set(ORBITLAB_PYTHON_OUT ${CMAKE_BINARY_DIR}/python)
set(PY_STUBS "")
foreach(proto IN LISTS ORBITLAB_PROTO_FILES)
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  list(APPEND PY_STUBS ${ORBITLAB_PYTHON_OUT}/${stem}_pb2.py ${ORBITLAB_PYTHON_OUT}/${stem}_pb2_grpc.py)
endforeach()
list(TRANSFORM ORBITLAB_PROTO_FILES PREPEND ${ORBITLAB_PROTO_DIR}/ OUTPUT_VARIABLE PROTO_PATHS)
# Debian's python3-grpc-tools bundles a protoc too old for proto3 `optional`, so the system
# protoc (matching python3-protobuf 3.21) runs with the grpc_python_plugin of grpc's own package.
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)
add_custom_command(OUTPUT ${PY_STUBS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ORBITLAB_PYTHON_OUT}
  COMMAND protobuf::protoc -I ${ORBITLAB_PROTO_DIR}
          --plugin=protoc-gen-grpc_python=${GRPC_PYTHON_PLUGIN}
          --python_out=${ORBITLAB_PYTHON_OUT} --grpc_python_out=${ORBITLAB_PYTHON_OUT}
          ${ORBITLAB_PROTO_FILES}
  WORKING_DIRECTORY ${ORBITLAB_PROTO_DIR}
  DEPENDS ${PROTO_PATHS}
  COMMENT "Generating Python gRPC stubs")
add_custom_target(orbitlab_python_stubs ALL DEPENDS ${PY_STUBS})
