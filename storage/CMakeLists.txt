# The trajectory file (trajectory_*.h) encodes the cell's paired points and
# decodes them into the controllers' planned points: storage sits above the
# engine and hw.
utcell_module(utcell_storage DIR storage DEPS SQLite::SQLite3 nlohmann_json::nlohmann_json
              zstd::libzstd_shared utcell_xxhash Eigen3::Eigen utcell_engine_cell utcell_hw)
