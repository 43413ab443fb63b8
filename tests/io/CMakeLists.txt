# owned by the io work; see io/CMakeLists.txt
