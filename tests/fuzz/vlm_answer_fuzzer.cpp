// A VLM server's response body: a judgement, or a problem that says why not;
// an accepted judgement is one of the rules with a confidence in 0..1, and
// token counts are never negative.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "lsre/label/vlm_answer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string body(reinterpret_cast<const char*>(data), size);
  for (const lsre::label::ChatAnswer& answer :
       {lsre::label::parse_chat_completion(body), lsre::label::parse_answer_content(body)}) {
    if (answer.judgement.has_value() == !answer.problem.empty()) std::abort();  // one or the other
    if (answer.usage.prompt < 0 || answer.usage.completion < 0 || answer.usage.total < 0) std::abort();
    if (answer.judgement) {
      const float confidence = answer.judgement->confidence;
      if (!(confidence >= 0.0F && confidence <= 1.0F)) std::abort();
      if (answer.judgement->unsafe == (answer.judgement->rule == "none")) std::abort();
    }
  }
  return 0;
}
