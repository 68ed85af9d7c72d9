tetlod_add_module(lod)
target_link_libraries(tetlod_lod PUBLIC Threads::Threads PRIVATE glm::glm Eigen3::Eigen ZLIB::ZLIB)
