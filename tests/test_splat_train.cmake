# OpenCV reads the EXR files back.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
target_link_libraries(${name} PRIVATE ${OpenCV_LIBS})
