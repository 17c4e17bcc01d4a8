# cafarm_store: the versioned SQLite schema (schema_v1.sql and the upgrades to
# versions 2 to 9, schema_v2.sql .. schema_v9.sql, embedded at build time)
# and the campaign store library used by the coordinator and the CLI.
find_package(SQLite3 REQUIRED)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schema_v1.sql CAFARM_SCHEMA_V1_SQL)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schema_v2.sql CAFARM_SCHEMA_V2_SQL)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schema_v3.sql CAFARM_SCHEMA_V3_SQL)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schema_v4.sql CAFARM_SCHEMA_V4_SQL)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schema_v5.sql CAFARM_SCHEMA_V5_SQL)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schema_v6.sql CAFARM_SCHEMA_V6_SQL)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schema_v7.sql CAFARM_SCHEMA_V7_SQL)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schema_v8.sql CAFARM_SCHEMA_V8_SQL)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schema_v9.sql CAFARM_SCHEMA_V9_SQL)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/schema_v1.sql
                                                                 ${CMAKE_CURRENT_SOURCE_DIR}/schema_v2.sql
                                                                 ${CMAKE_CURRENT_SOURCE_DIR}/schema_v3.sql
                                                                 ${CMAKE_CURRENT_SOURCE_DIR}/schema_v4.sql
                                                                 ${CMAKE_CURRENT_SOURCE_DIR}/schema_v5.sql
                                                                 ${CMAKE_CURRENT_SOURCE_DIR}/schema_v6.sql
                                                                 ${CMAKE_CURRENT_SOURCE_DIR}/schema_v7.sql
                                                                 ${CMAKE_CURRENT_SOURCE_DIR}/schema_v8.sql
                                                                 ${CMAKE_CURRENT_SOURCE_DIR}/schema_v9.sql)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/schema_sql.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/schema_sql.hpp @ONLY)
# One Store class, its source split by concern (store_internal.hpp: the helpers
# they share; store_schema.cpp alone includes the generated schema_sql.hpp).
add_library(cafarm_store STATIC
            ${CMAKE_CURRENT_SOURCE_DIR}/store_internal.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/store_open.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/store_schema.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/store_campaign.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/store_lock.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/store_write.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/store_checkpoints.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/store_merge.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/store_verify.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/store_query.cpp
)
target_include_directories(cafarm_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(cafarm_store PUBLIC cafarm_sim SQLite::SQLite3)
