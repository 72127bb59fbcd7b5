add_library(headstart_learn
  action_selection.cpp
  fourier_basis.cpp
  linear_q.cpp
  schedule.cpp
  tabular_q.cpp)
add_library(headstart::learn ALIAS headstart_learn)
target_link_libraries(headstart_learn PUBLIC headstart::core PRIVATE headstart::warnings)
