tetlod_add_module(io)
target_link_libraries(tetlod_io PUBLIC tetlod::lod PRIVATE ZLIB::ZLIB nlohmann_json::nlohmann_json)
