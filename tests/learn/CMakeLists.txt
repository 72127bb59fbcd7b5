foreach(name action_selection encoding_text fourier_basis imitation linear_q novelty offline_q schedule state_encoding
             tabular_q wundt)
  headstart_add_test(learn_${name}_test SOURCES ${name}_test.cpp LIBS headstart::learn)
endforeach()
