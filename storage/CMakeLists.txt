utcell_module(utcell_storage DIR storage DEPS SQLite::SQLite3 nlohmann_json::nlohmann_json
              zstd::libzstd_shared utcell_xxhash)
