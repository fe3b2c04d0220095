# Modules in dependency order (each may use only those above it); see docs/architecture.md.
add_subdirectory(msgs)
add_subdirectory(core)
add_subdirectory(physics)
add_subdirectory(robot)
add_subdirectory(control)
add_subdirectory(sim)
add_subdirectory(io)
add_subdirectory(app)
