# Generated C++ messages and gRPC stubs, compiled once into one library.
set(ORBITLAB_PROTO_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${ORBITLAB_PROTO_GEN})

add_library(orbitlab_proto STATIC)
set(ORBITLAB_PROTOS orbitlab/v1/orbitlab.proto)
target_sources(orbitlab_proto PRIVATE ${ORBITLAB_PROTOS})
protobuf_generate(TARGET orbitlab_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${ORBITLAB_PROTO_GEN})
protobuf_generate(TARGET orbitlab_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${ORBITLAB_PROTO_GEN})
target_include_directories(orbitlab_proto PUBLIC ${ORBITLAB_PROTO_GEN})
target_link_libraries(orbitlab_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
# Generated code is not ours to lint.
target_compile_options(orbitlab_proto PRIVATE -w)

# The store's own messages (old encodings its migrations read): C++ only, not part of the API.
add_library(orbitlab_store_proto STATIC)
target_sources(orbitlab_store_proto PRIVATE orbitlab/store/schema3.proto orbitlab/store/units.proto)
protobuf_generate(TARGET orbitlab_store_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${ORBITLAB_PROTO_GEN})
target_link_libraries(orbitlab_store_proto PUBLIC orbitlab_proto)
target_compile_options(orbitlab_store_proto PRIVATE -w)

set(ORBITLAB_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR} PARENT_SCOPE)
set(ORBITLAB_PROTO_FILES ${ORBITLAB_PROTOS} PARENT_SCOPE)
