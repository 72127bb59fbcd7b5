add_library(headstart_learn
  action_selection.cpp
  encoding_text.cpp
  fourier_basis.cpp
  imitation.cpp
  linear_q.cpp
  novelty.cpp
  offline_q.cpp
  schedule.cpp
  state_encoding.cpp
  tabular_q.cpp
  wundt.cpp)
add_library(headstart::learn ALIAS headstart_learn)
target_link_libraries(headstart_learn PUBLIC headstart::core PRIVATE headstart::warnings)
