# urdfdom's headers include TinyXML's; the loader's own pass parses with libxml2.
find_library(HEADSTART_TINYXML_LIBRARY tinyxml REQUIRED)

add_library(headstart_sim robot_model.cpp kinematics.cpp camera.cpp world.cpp bullet_version.cpp)
add_library(headstart::sim ALIAS headstart_sim)
target_link_libraries(headstart_sim
  PUBLIC headstart::core
  PRIVATE headstart_bullet headstart_urdfdom LibXml2::LibXml2 ${HEADSTART_TINYXML_LIBRARY} headstart::warnings)
