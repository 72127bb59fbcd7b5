foreach(name action_selection fourier_basis linear_q schedule tabular_q)
  headstart_add_test(learn_${name}_test SOURCES ${name}_test.cpp LIBS headstart::learn)
endforeach()
