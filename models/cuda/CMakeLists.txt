# models/cuda: the CUDA engine, built when LSRE_WITH_CUDA is ON, for
# sm_80 (A100) and sm_90 (H100). The build machines have the CUDA 13 toolkit
# but no GPU: everything here compiles in CI; the GPU checks run where a GPU is
# (tests/cuda/run-on-gpu.sh).
find_package(CUDAToolkit REQUIRED)
add_library(lsre_models_cuda src/cuda_engine.cu src/kernels.cu)
add_library(lsre::models_cuda ALIAS lsre_models_cuda)
target_include_directories(lsre_models_cuda PUBLIC include)
target_link_libraries(lsre_models_cuda PUBLIC lsre::models PRIVATE CUDA::cudart)
set_target_properties(lsre_models_cuda PROPERTIES CUDA_ARCHITECTURES "80;90" POSITION_INDEPENDENT_CODE ON)
target_compile_options(lsre_models_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-Xcompiler=-Wall>)
