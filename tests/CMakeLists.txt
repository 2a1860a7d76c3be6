# Each subfolder with a CMakeLists.txt is added in name order.
dozer_add_subdirectories()
