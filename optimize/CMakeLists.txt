find_package(NLopt REQUIRED)

# NLopt appears only in optimizer.cpp; the rest of optimize/ sees optimizer.h.
add_library(arthro_optimize
  fit.cpp
  implant_objective.cpp
  optimizer.cpp
  sensitivity.cpp
)
target_link_libraries(arthro_optimize PUBLIC arthro_sim arthro_mesh arthro_common PRIVATE NLopt::nlopt)
