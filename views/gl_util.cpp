#include "views/gl_util.h"
#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

namespace hc::views {

namespace {

// The info log of a shader (glGetShaderiv, glGetShaderInfoLog) or a program (the Program pair).
template <class GetIv, class GetLog>
std::string infoLog(GLuint id, GetIv getIv, GetLog getLog) {
  GLint len = 0;
  getIv(id, GL_INFO_LOG_LENGTH, &len);
  std::vector<char> log(size_t(std::max(len, 0)) + 1, '\0');
  getLog(id, len, nullptr, log.data());
  return log.data();
}

GLuint compileShader(GLenum type, const char* source) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &source, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    const std::string log = infoLog(s, glGetShaderiv, glGetShaderInfoLog);
    glDeleteShader(s);
    throw std::runtime_error("shader compile failed: " + log);
  }
  return s;
}

} // namespace

ShaderProgram::~ShaderProgram() {
  if (m_id) glDeleteProgram(m_id);
}

void ShaderProgram::build(const char* vertexSource, const char* fragmentSource) {
  GLuint vs = compileShader(GL_VERTEX_SHADER, vertexSource);
  GLuint fs = compileShader(GL_FRAGMENT_SHADER, fragmentSource);
  m_id = glCreateProgram();
  glAttachShader(m_id, vs);
  glAttachShader(m_id, fs);
  glLinkProgram(m_id);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(m_id, GL_LINK_STATUS, &ok);
  if (!ok) {
    const std::string log = infoLog(m_id, glGetProgramiv, glGetProgramInfoLog);
    glDeleteProgram(m_id);
    m_id = 0;
    throw std::runtime_error("shader link failed: " + log);
  }
}

void ShaderProgram::use() const { glUseProgram(m_id); }
GLint ShaderProgram::uniform(const char* name) const { return glGetUniformLocation(m_id, name); }
void ShaderProgram::setMat4(const char* name, const Eigen::Matrix4f& m) const {
  glUniformMatrix4fv(uniform(name), 1, GL_FALSE, m.data());
}
void ShaderProgram::setVec4(const char* name, const Eigen::Vector4f& v) const {
  glUniform4f(uniform(name), v.x(), v.y(), v.z(), v.w());
}
void ShaderProgram::setVec3(const char* name, const Eigen::Vector3f& v) const {
  glUniform3f(uniform(name), v.x(), v.y(), v.z());
}
void ShaderProgram::setFloat(const char* name, float v) const { glUniform1f(uniform(name), v); }
void ShaderProgram::setInt(const char* name, int v) const { glUniform1i(uniform(name), v); }

void checkGl(const char* where) {
  GLenum e = glGetError();
  if (e != GL_NO_ERROR) throw std::runtime_error(std::string("OpenGL error ") + std::to_string(e) + " at " + where);
}

std::string glDescription() {
  auto s = [](GLenum n) {
    const GLubyte* t = glGetString(n);
    return t ? std::string(reinterpret_cast<const char*>(t)) : std::string("?");
  };
  return s(GL_VENDOR) + " / " + s(GL_RENDERER) + " / " + s(GL_VERSION);
}

} // namespace hc::views
